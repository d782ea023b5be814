// Backend::learn_ql on the CPU, the twin of shaders/ql.comp: the same kernels/ql.h per learner, threaded over all
// learners of the batch.
// A learner's table (F x A floats, 4 KB for the rotations) stays in the worker's L1 for the whole run.
#include <algorithm>
#include <chrono>

#include "backends/ql_learners.hpp"
#include "kernel_math.hpp"
#include "thread_pool.hpp"

namespace pe {

QlLearned learn_ql_on_cpu(ThreadPool& threads, const QlProblem& problem, const QlSchedule& schedule) {
    const std::uint32_t frames = problem.frames, transforms = problem.transforms, characters = schedule.characters;
    const std::uint64_t learners = std::uint64_t(characters) * transforms;
    QlLearned learned;
    learned.learner_errors.resize(std::size_t(schedule.learned_iterations()) * learners);
    learned.policies.resize(learners * frames);
    if (schedule.keep_q_tables) learned.q_tables.assign(learners * frames * problem.max_actions, 0.0f);
    const glm::uvec2 key(std::uint32_t(schedule.seed), std::uint32_t(schedule.seed >> 32));
    const std::uint32_t trace_reach = kernel::ql_trace_reach(schedule.gamma * schedule.lambda, schedule.trace_cut, frames);
    const std::uint64_t slots = std::uint64_t(frames) * problem.max_actions;

    const auto start = std::chrono::steady_clock::now();
    threads.parallel_for(learners, [&](std::uint64_t begin, std::uint64_t end) {
        std::vector<float> q(std::size_t(frames) * problem.max_actions);
        std::vector<std::uint32_t> path(frames);
        for (std::uint64_t id = begin; id < end; ++id) {
            const std::uint32_t character = std::uint32_t(id / transforms), transform = std::uint32_t(id % transforms);
            const kernel::QlLearner learner{q.data(),
                                            path.data(),
                                            problem.original.data() + transform,
                                            transforms,
                                            problem.action_values.data() + std::size_t(transform) * problem.max_actions,
                                            problem.action_counts[transform],
                                            frames,
                                            problem.start[transform]};
            std::fill(q.begin(), q.end(), 0.0f);
            if (!schedule.start_q_tables.empty()) {
                for (std::uint32_t s = 0; s < frames; ++s) {
                    std::copy_n(schedule.start_q_tables.begin() + id * slots + std::size_t(s) * problem.max_actions,
                                learner.actions, q.begin() + std::size_t(s) * learner.actions);
                }
            }
            for (std::uint32_t i = schedule.first_iteration; i < schedule.end_iteration; ++i) {
                const float epsilon = kernel::ql_epsilon(i, schedule.iterations, schedule.epsilon_first, schedule.epsilon_last);
                for (std::uint32_t step = 0; step < schedule.steps; ++step) {
                    kernel::ql_episode(learner, key, i * schedule.steps + step, character, transform, epsilon,
                                       schedule.alpha, schedule.gamma, schedule.lambda, trace_reach);
                }
                const std::size_t row = std::size_t(i - schedule.first_iteration) * transforms + transform;
                learned.learner_errors[row * characters + character] = kernel::ql_greedy_rollout(learner);
            }
            std::copy(path.begin(), path.end(), learned.policies.begin() + id * frames);
            if (schedule.keep_q_tables) {
                for (std::uint32_t s = 0; s < frames; ++s) {
                    std::copy_n(q.begin() + std::size_t(s) * learner.actions, learner.actions,
                                learned.q_tables.begin() + id * slots + std::size_t(s) * problem.max_actions);
                }
            }
        }
    });
    learned.learn_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return learned;
}

}  // namespace pe
