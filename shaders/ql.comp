#version 450
// A slice of a Q-learning run for one chunk of characters: `episodes` episodes of every learner (a character's
// QL node for one transformation), one invocation per learner, a workgroup per LANES characters of the same
// transformation so that every lane scans the same number of actions. A run is one submit of such slices,
// iteration after iteration (host/backends/vulkan_ql.cpp says why it is sliced at all). The Q tables live in device
// memory between slices, lane-interleaved so that a workgroup's scans of one frame's actions read consecutive
// addresses; lanes share nothing, so no barriers.
#extension GL_GOOGLE_include_directive : require
#include "dispatch.h"

layout(local_size_x_id = 0) in;                   // LANES
layout(constant_id = 1) const uint FRAMES = 25u;
layout(constant_id = 2) const uint TRANSFORMS = 6u;
layout(constant_id = 3) const uint MAX_ACTIONS = 40u;

// A slice (kernels/dispatch.h: QlPush) that starts or ends inside an episode or the roll-out finds or leaves the
// learner's QlEpisodeState and path in `states`.

// Problem: start[TRANSFORMS], then original[FRAMES][TRANSFORMS], then action_value[TRANSFORMS][MAX_ACTIONS].
layout(std430, binding = 0) readonly buffer Problem { float problem[]; };
layout(std430, binding = 1) readonly buffer ActionCounts { uint action_count[]; };
layout(std430, binding = 2) buffer Tables { float tables[]; };                // [workgroup][frame][action][lane]
layout(std430, binding = 3) writeonly buffer Errors { float errors[]; };      // [iteration][transform][character]
layout(std430, binding = 4) writeonly buffer Policies { uint policies[]; };   // [character][transform][frame]
layout(std430, binding = 5) buffer States { uint states[]; };   // [character][transform][4 + FRAMES], where split

layout(push_constant) uniform Push { QlPush push; };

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

const uint STATE_WORDS = 4u + FRAMES;

void load_state(uint learner, uint frames, out QlEpisodeState state) {
    uint base = learner * STATE_WORDS;
    state.learned = uintBitsToFloat(states[base]);
    state.action = states[base + 1u];
    state.trace_first = states[base + 2u];
    state.error_sum = uintBitsToFloat(states[base + 3u]);
    for (uint f = 0u; f < frames; ++f) path[f] = states[base + 4u + f];
}

void save_state(uint learner, uint frames, QlEpisodeState state) {
    uint base = learner * STATE_WORDS;
    states[base] = floatBitsToUint(state.learned);
    states[base + 1u] = state.action;
    states[base + 2u] = state.trace_first;
    states[base + 3u] = floatBitsToUint(state.error_sum);
    for (uint f = 0u; f < frames; ++f) states[base + 4u + f] = path[f];
}

void main() {
    uint blocks_per_transform = (push.characters + gl_WorkGroupSize.x - 1u) / gl_WorkGroupSize.x;
    transform = gl_WorkGroupID.x / blocks_per_transform;
    uint lane = gl_LocalInvocationID.x;
    uint character = (gl_WorkGroupID.x % blocks_per_transform) * gl_WorkGroupSize.x + lane;
    if (character >= push.characters) return;
    actions = action_count[transform];
    table_base = gl_WorkGroupID.x * FRAMES * MAX_ACTIONS * gl_WorkGroupSize.x + lane;
    uint learner = character * TRANSFORMS + transform;

    if ((push.flags & QL_ZERO_ROWS) != 0u) {
        for (uint s = push.first_frame; s < push.end_frame; ++s)
            for (uint a = 0u; a < actions; ++a) QL_Q(s, a) = 0.0;
        return;
    }
    uvec2 key = uvec2(push.key_low, push.key_high);
    uint step = push.first_step;
    uint frame = push.first_frame;
    QlEpisodeState state;
    if (frame != 0u) load_state(learner, frame, state);
    while (step < push.end_step || (step == push.end_step && frame < push.end_frame)) {
        uint stop = step == push.end_step ? push.end_frame : FRAMES;
        if (step < push.steps) {
            ql_episode_frames(state, key, push.iteration * push.steps + step, push.first_character + character, transform,
                              push.epsilon, push.alpha, push.gamma, push.lambda, push.trace_reach, frame, stop);
        } else {
            ql_rollout_frames(state, frame, stop);
        }
        frame = stop == FRAMES ? 0u : stop;
        step += stop == FRAMES ? 1u : 0u;
    }
    if (frame != 0u) save_state(learner, frame, state);
    if (step == push.steps + 1u) {
        uint row = (push.iteration - push.first_iteration) * TRANSFORMS + transform;
        errors[row * push.characters + character] = state.error_sum;
        for (uint f = 0u; f < FRAMES; ++f) policies[learner * FRAMES + f] = path[f];
    }
}
