// One Q-learning node (the paper's section 5): Watkins Q(lambda) over the frames of one transformation.
//
// States are frames 0..F-1, visited in order; the episode ends after frame F-1's action (terminal value 0).
// Action a adds action_value[a] to the learned value: learned(f) = learned(f-1) + action_value[a_f], with
// learned(-1) = start. The reward of frame f's action is -|learned(f) - original(f)|.
// A step is one episode (frame 0 to F-1: F Q-updates); an iteration is `steps` episodes at one exploration rate,
// after which the greedy policy's motion is rolled out and its error recorded (host/ql/ql.hpp says more).
//
// Traces: every state is visited once per episode, so the non-zero eligibility traces are exactly the frames
// visited since the last exploratory action, with E = (gamma*lambda)^(age). The episode's own path (the action
// taken at each frame) is therefore the trace list; an update walks it back to the last cut, never the table.
//
// The same source runs per invocation in shaders/ql.comp (the table in shared memory) and per learner in the CPU
// backend. The includer reaches one learner's data through these names:
//   QL_Q(s, a)            the learner's Q value, an lvalue
//   QL_PATH(f)            the action taken at frame f in the current episode (an lvalue; greedy after a rollout)
//   QL_ORIGINAL(f)        the reference value at frame f
//   QL_ACTION_VALUE(a)    the increment action a adds
//   QL_ACTIONS, QL_FRAMES, QL_START
//   QL_LEARNER_ONLY, QL_LEARNER_PARAM, QL_LEARNER_ARG   how the learner is passed (nothing in GLSL, where those
//                         names are the shader's globals; a QlLearner in C++)
//   QL_PRECISE            GLSL `precise`: a device must not fuse these multiply-adds, as the C++ (built with
//                         -ffp-contract=off) does not, or a last-bit difference could flip a greedy action
#ifndef POPENGINE_KERNELS_QL_H
#define POPENGINE_KERNELS_QL_H
#include "common.h"
#include "philox.h"

#ifdef __cplusplus
struct QlLearner {
    float* q;                     // frames x actions, frame-major
    uint* path;                   // frames
    const float* original;        // original(f) = original[f * original_stride]
    uint original_stride;
    const float* action_values;   // actions
    uint actions;
    uint frames;
    float start;
};
#define QL_Q(s, a) learner.q[(s) * learner.actions + (a)]
#define QL_PATH(f) learner.path[f]
#define QL_ORIGINAL(f) learner.original[(f) * learner.original_stride]
#define QL_ACTION_VALUE(a) learner.action_values[a]
#define QL_ACTIONS learner.actions
#define QL_FRAMES learner.frames
#define QL_START learner.start
#define QL_LEARNER_ONLY QlLearner learner
#define QL_LEARNER_PARAM QlLearner learner,
#define QL_LEARNER_ARG learner,
#define QL_PRECISE
#endif

// Distinguishes the QL streams of Philox counters from any other user of the same seed.
const uint QL_RANDOM_STREAM = 0x514C0000u;

// The four random words of frames 2j and 2j+1 of one episode of one learner: each decision spends two
// (an exploration test and a uniform action), so one Philox block serves two frames.
KERNEL_FN uvec4 ql_random_block(uvec2 key, uint episode, uint frame, uint character, uint transform, uint frames) {
    uint blocks_per_episode = (frames + 1u) / 2u;
    return philox4x32_10(uvec4(episode * blocks_per_episode + frame / 2u, character, transform, QL_RANDOM_STREAM), key);
}

KERNEL_FN uvec2 ql_decision_words(uvec4 block, uint frame) {
    return (frame & 1u) == 0u ? uvec2(block.x, block.y) : uvec2(block.z, block.w);
}

// The exploration rate of an iteration: linear from `first` (iteration 0) to `last` (the final iteration).
KERNEL_FN float ql_epsilon(uint iteration, uint iterations, float first, float last) {
    if (iterations <= 1u) return first;
    return first + (last - first) * (float(iteration) / float(iterations - 1u));
}

// Epsilon-greedy: with probability epsilon a uniform action (which may be the greedy one), else the greedy one.
KERNEL_FN uint ql_epsilon_greedy(uint greedy, uvec2 words, float epsilon, uint actions) {
    return philox_unit_float(words.x) < epsilon ? mul_hi(words.y, actions) : greedy;
}

// How many frames an update's trace walk reaches back at most: the first k whose trace (gamma*lambda)^k,
// multiplied up as the walk multiplies it, is below `cut`, at most `frames`. A cut of 0 never cuts (every trace is
// walked, as Watkins' Q(lambda) states it); a cut c bounds an episode's walks to F x log(c)/log(gamma*lambda) steps.
KERNEL_FN uint ql_trace_reach(float decay, float cut, uint frames) {
    uint reach = 0u;
    float trace = 1.0f;
    while (reach < frames && trace >= cut) {
        trace *= decay;
        ++reach;
    }
    return reach;
}

KERNEL_FN float ql_reward(float learned, float original) {
    return -abs(learned - original);
}

// The first action of the largest Q value at `frame`: ties go to the lowest index on both backends. Selects
// rather than a branch: a new maximum is unpredictable, and the lanes of a workgroup stay converged.
KERNEL_FN uint ql_greedy_action(QL_LEARNER_PARAM uint frame) {
    uint best = 0u;
    float best_q = QL_Q(frame, 0u);
    for (uint a = 1u; a < QL_ACTIONS; ++a) {
        float q = QL_Q(frame, a);
        bool better = q > best_q;
        best_q = better ? q : best_q;
        best = better ? a : best;
    }
    return best;
}

// Where an episode (or a roll-out) stands after some of its frames, so that it can go on in another call: a
// Vulkan device whose loops are bounded (host/backends/vulkan_ql.cpp) runs one over several dispatches, keeping
// this and the path in a buffer between them. The roll-out uses `learned` and keeps its error sum in `error_sum`.
struct QlEpisodeState {
    float learned;       // the value reached at the last frame run
    uint action;         // the action chosen for the next frame
    uint trace_first;    // the oldest frame whose trace is non-zero
    float error_sum;     // the roll-out's sum of |learned - original| so far
};

// Frames [first, end) of one episode of Watkins Q(lambda) (Sutton & Barto, 1998, Figure 7.14), updating the
// learner's Q table; at first = 0 the episode starts (state is set), otherwise state and QL_PATH(0..first-1) are
// where frame first - 1 left them. Run in one call or in several, an episode takes the same steps.
// The next action is chosen before the update; it is exploratory when its Q value is below the maximum (a random
// draw that ties the greedy value is greedy), and then the traces are cut: the update of this step still uses
// the old traces, later updates reach back no further than the next frame. An update also reaches back at most
// `trace_reach` frames (ql_trace_reach): without a cut and without exploration the traces reach frame 0, and an
// episode's walks take F(F+1)/2 steps.
KERNEL_FN void ql_episode_frames(QL_LEARNER_PARAM KERNEL_INOUT(QlEpisodeState) state, uvec2 key, uint episode,
                                 uint character, uint transform, float epsilon, float alpha, float gamma, float lambda,
                                 uint trace_reach, uint first, uint end) {
    float decay = gamma * lambda;
    // Frames 2j and 2j+1 share a block: the block of `first` is the one its decision for first + 1 reads.
    uvec4 block = ql_random_block(key, episode, first, character, transform, QL_FRAMES);
    if (first == 0u) {
        state.action = ql_epsilon_greedy(ql_greedy_action(QL_LEARNER_ARG 0u), ql_decision_words(block, 0u), epsilon,
                                         QL_ACTIONS);
        state.learned = QL_START;
        state.trace_first = 0u;
    }
    for (uint f = first; f < end; ++f) {
        state.learned += QL_ACTION_VALUE(state.action);
        QL_PRECISE float target = ql_reward(state.learned, QL_ORIGINAL(f));
        uint next_action = 0u;
        bool next_explores = false;
        uint next = f + 1u;
        if (next < QL_FRAMES) {
            uint greedy = ql_greedy_action(QL_LEARNER_ARG next);
            float best = QL_Q(next, greedy);
            if ((next & 1u) == 0u) block = ql_random_block(key, episode, next, character, transform, QL_FRAMES);
            next_action = ql_epsilon_greedy(greedy, ql_decision_words(block, next), epsilon, QL_ACTIONS);
            next_explores = QL_Q(next, next_action) < best;
            target += gamma * best;
        }
        QL_PATH(f) = state.action;
        // Frames after f are untouched here, so `best` above stays the maximum the next step sees.
        float step = alpha * (target - QL_Q(f, state.action));
        float trace = 1.0f;
        uint oldest = next > trace_reach ? max(state.trace_first, next - trace_reach) : state.trace_first;
        for (uint k = next; k > oldest; --k) {
            uint s = k - 1u;
            QL_PRECISE float updated = QL_Q(s, QL_PATH(s)) + step * trace;
            QL_Q(s, QL_PATH(s)) = updated;
            trace *= decay;
        }
        if (next_explores) state.trace_first = next;
        state.action = next_action;
    }
}

// A whole episode in one call.
KERNEL_FN void ql_episode(QL_LEARNER_PARAM uvec2 key, uint episode, uint character, uint transform, float epsilon, float alpha,
                float gamma, float lambda, uint trace_reach) {
    QlEpisodeState state;
    ql_episode_frames(QL_LEARNER_ARG state, key, episode, character, transform, epsilon, alpha, gamma, lambda, trace_reach,
                      0u, QL_FRAMES);
}

// Frames [first, end) of the greedy policy's roll-out from `start`, leaving its actions in QL_PATH and adding
// |learned - original| to state.error_sum; at first = 0 the roll-out starts.
KERNEL_FN void ql_rollout_frames(QL_LEARNER_PARAM KERNEL_INOUT(QlEpisodeState) state, uint first, uint end) {
    if (first == 0u) {
        state.learned = QL_START;
        state.error_sum = 0.0f;
    }
    for (uint f = first; f < end; ++f) {
        uint action = ql_greedy_action(QL_LEARNER_ARG f);
        QL_PATH(f) = action;
        state.learned += QL_ACTION_VALUE(action);
        state.error_sum += abs(state.learned - QL_ORIGINAL(f));
    }
}

// The whole roll-out; returns the sum over frames of |learned - original|: this learner's share of the paper's
// Figure 8 error.
KERNEL_FN float ql_greedy_rollout(QL_LEARNER_ONLY) {
    QlEpisodeState state;
    ql_rollout_frames(QL_LEARNER_ARG state, 0u, QL_FRAMES);
    return state.error_sum;
}

#ifdef __cplusplus
#undef QL_Q
#undef QL_PATH
#undef QL_ORIGINAL
#undef QL_ACTION_VALUE
#undef QL_ACTIONS
#undef QL_FRAMES
#undef QL_START
#undef QL_LEARNER_ONLY
#undef QL_LEARNER_PARAM
#undef QL_LEARNER_ARG
#undef QL_PRECISE
#endif

#endif
