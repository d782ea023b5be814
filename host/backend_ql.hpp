// Q-learning as a backend operation (Backend::learn_ql): the problem a batch of learners learns, how they learn
// it, and what comes back, in the layouts of kernels/ql.h. The QL driver (host/ql) builds these from a reference
// motion and a ql::Config; both backends run every learner from the same kernel source.
#pragma once
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace pe {

// One learner per (character, transform); every character learns the same problem.
struct QlProblem {
    std::uint32_t frames = 0, transforms = 0, max_actions = 0;
    std::vector<float> start;                   // [transform]: learned(-1)
    std::vector<float> original;                // [frame][transform]
    std::vector<float> action_values;           // [transform][max_actions], zero-padded
    std::vector<std::uint32_t> action_counts;   // [transform], each in [2, max_actions]
};

// How each learner learns: `iterations` of `steps` episodes, epsilon linear from epsilon_first (iteration 0)
// to epsilon_last (the last one), Watkins Q(lambda) updates with alpha, gamma, lambda, traces below trace_cut
// dropped (0: none; kernels/ql.h: ql_trace_reach).
// One call learns iterations [first_iteration, end_iteration) of them, from start_q_tables (laid out as
// QlLearned::q_tables) or, when that is empty, from Q = 0; learner_errors then holds those iterations only. So a
// run learned in several calls, each continuing the last one's tables, equals the run learned in one.
struct QlSchedule {
    std::uint32_t characters = 1;
    std::uint32_t iterations = 1;
    std::uint32_t steps = 1;
    float alpha = 0.1f, gamma = 0.9f, lambda = 0.9f;
    float epsilon_first = 0.1f, epsilon_last = 0.0f;
    float trace_cut = 0.0f;
    std::uint64_t seed = 1;
    bool keep_q_tables = false;
    std::uint32_t first_iteration = 0, end_iteration = 1;
    std::span<const float> start_q_tables;

    std::uint32_t learned_iterations() const { return end_iteration - first_iteration; }
};

struct QlLearned {
    std::vector<float> learner_errors;           // [iteration][transform][character]: sums over frames
    std::vector<std::uint32_t> policies;         // [character][transform][frame]: greedy actions
    std::vector<float> q_tables;                 // [character][transform][frame][max_actions], when kept
    double learn_seconds = 0;                    // the learning itself, without set-up and read-back
    std::optional<double> device_seconds;        // the device's own time, where it has timestamps
};

}  // namespace pe
