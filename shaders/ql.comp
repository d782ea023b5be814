#version 450
// A slice of a Q-learning run for one chunk of characters: `episodes` episodes of every learner (a character's
// QL node for one transformation), one invocation per learner, a workgroup per LANES characters of the same
// transformation so that every lane scans the same number of actions. A run is one submit of such slices,
// iteration after iteration (host/backends/vulkan_ql.cpp says why it is sliced at all). The Q tables live in device
// memory between slices, lane-interleaved so that a workgroup's scans of one frame's actions read consecutive
// addresses; lanes share nothing, so no barriers.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x_id = 0) in;                   // LANES
layout(constant_id = 1) const uint FRAMES = 25u;
layout(constant_id = 2) const uint TRANSFORMS = 6u;
layout(constant_id = 3) const uint MAX_ACTIONS = 40u;

const uint ZERO_TABLES = 1u;     // the first slice of a run that is given no tables starts from Q = 0
const uint ROLL_OUT = 2u;        // the last slice of an iteration records the greedy policy and its error

// Problem: start[TRANSFORMS], then original[FRAMES][TRANSFORMS], then action_value[TRANSFORMS][MAX_ACTIONS].
layout(std430, binding = 0) readonly buffer Problem { float problem[]; };
layout(std430, binding = 1) readonly buffer ActionCounts { uint action_count[]; };
layout(std430, binding = 2) buffer Tables { float tables[]; };                // [workgroup][frame][action][lane]
layout(std430, binding = 3) writeonly buffer Errors { float errors[]; };      // [iteration][transform][character]
layout(std430, binding = 4) writeonly buffer Policies { uint policies[]; };   // [character][transform][frame]

layout(push_constant) uniform Push {
    uint key_low;
    uint key_high;
    uint first_character;   // of this chunk in the batch: names the random streams
    uint characters;        // in this chunk
    uint iteration;
    uint steps;             // episodes per iteration
    uint first_step;        // of this slice, within the iteration
    uint episodes;          // in this slice
    float alpha;
    float gamma;
    float lambda;
    float epsilon;          // of this iteration (kernels/ql.h: ql_epsilon, on the host)
    uint flags;
    uint trace_reach;       // kernels/ql.h: ql_trace_reach
    uint first_iteration;   // of this run's call: errors hold its iterations only
} push;

uint table_base;
uint transform;
uint actions;
uint path[FRAMES];

#define QL_Q(s, a) tables[table_base + ((s) * MAX_ACTIONS + (a)) * gl_WorkGroupSize.x]
#define QL_PATH(f) path[f]
#define QL_ORIGINAL(f) problem[TRANSFORMS + (f) * TRANSFORMS + transform]
#define QL_ACTION_VALUE(a) problem[TRANSFORMS + FRAMES * TRANSFORMS + transform * MAX_ACTIONS + (a)]
#define QL_ACTIONS actions
#define QL_FRAMES FRAMES
#define QL_START problem[transform]
#define QL_LEARNER_ONLY
#define QL_LEARNER_PARAM
#define QL_LEARNER_ARG
#define QL_PRECISE precise
#include "ql.h"

void main() {
    uint blocks_per_transform = (push.characters + gl_WorkGroupSize.x - 1u) / gl_WorkGroupSize.x;
    transform = gl_WorkGroupID.x / blocks_per_transform;
    uint lane = gl_LocalInvocationID.x;
    uint character = (gl_WorkGroupID.x % blocks_per_transform) * gl_WorkGroupSize.x + lane;
    if (character >= push.characters) return;
    actions = action_count[transform];
    table_base = gl_WorkGroupID.x * FRAMES * MAX_ACTIONS * gl_WorkGroupSize.x + lane;

    if ((push.flags & ZERO_TABLES) != 0u) {
        for (uint s = 0u; s < FRAMES; ++s)
            for (uint a = 0u; a < actions; ++a) QL_Q(s, a) = 0.0;
    }
    uvec2 key = uvec2(push.key_low, push.key_high);
    for (uint e = 0u; e < push.episodes; ++e) {
        ql_episode(key, push.iteration * push.steps + push.first_step + e, push.first_character + character, transform,
                   push.epsilon, push.alpha, push.gamma, push.lambda, push.trace_reach);
    }
    if ((push.flags & ROLL_OUT) != 0u) {
        uint row = (push.iteration - push.first_iteration) * TRANSFORMS + transform;
        errors[row * push.characters + character] = ql_greedy_rollout();
        uint learner = character * TRANSFORMS + transform;
        for (uint f = 0u; f < FRAMES; ++f) policies[learner * FRAMES + f] = path[f];
    }
}
