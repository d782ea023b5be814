// Backend::start_ql of both backends: the CPU's threaded over learners, the Vulkan device's one submit a call.
#pragma once
#include "../backend_ql.hpp"

namespace pe {
class ThreadPool;
namespace vk {
class Context;
}

// The result's host memory is checked by the QL driver; the Vulkan learner checks the device's limits and throws
// ResourceError before any work.
std::unique_ptr<QlSession> start_ql_on_cpu(ThreadPool& threads, const QlProblem& problem, const QlSchedule& schedule);
std::unique_ptr<QlSession> start_ql_on_vulkan(vk::Context& context, const QlProblem& problem, const QlSchedule& schedule);

}  // namespace pe
