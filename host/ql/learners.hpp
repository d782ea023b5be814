// Inside pe::ql: the problem as both backends' learners read it, and what they hand back, in the kernel's layouts.
#pragma once
#include <cstdint>
#include <optional>
#include <vector>

#include "ql/ql.hpp"

namespace pe::vk {
class Context;
}

namespace pe {
class ThreadPool;
}

namespace pe::ql {

struct Problem {
    std::uint32_t frames = 0, transforms = 0, max_actions = 0;
    std::vector<float> start;                   // [transform]
    std::vector<float> original;                // [frame][transform]
    std::vector<float> action_values;           // [transform][max_actions], zero-padded
    std::vector<std::uint32_t> action_counts;   // [transform]
};

struct Learned {
    std::vector<float> learner_errors;           // [iteration][transform][character]: sums over frames
    std::vector<std::uint32_t> policies;         // [character][transform][frame]: greedy actions
    std::vector<float> q_tables;                 // [character][transform][frame][max_actions], when kept
    double learn_seconds = 0;
    std::optional<double> device_seconds;
};

// The host memory of the results is checked by run(); the Vulkan learner checks the device's limits and throws
// ResourceError before any work.
Learned learn_on_cpu(ThreadPool& threads, const Problem& problem, const Config& config);
Learned learn_on_vulkan(vk::Context& context, const Problem& problem, const Config& config);

}  // namespace pe::ql
