// Backend::learn_ql on the CPU, the twin of shaders/ql.comp: the same kernels/ql.h per learner, threaded over all
// learners of the batch. A session keeps every learner's table, path and errors in host memory between calls, so a
// call copies nothing in or out; a learner's table (F x A floats, 4 KB for the rotations) stays in the worker's
// L1 for the iterations of one call.

#include <algorithm>
#include <chrono>
#include <string>

#include "ql_learners.hpp"
#include "../errors.hpp"
#include "../kernel_math.hpp"
#include "../thread_pool.hpp"

namespace pe {
namespace {

class CpuQlSession final : public QlSession {
public:
    CpuQlSession(ThreadPool& threads, const QlProblem& problem, const QlSchedule& schedule)
        : QlSession(schedule),
          threads_(threads),
          problem_(problem),
          learners_(std::uint64_t(schedule.characters) * problem.transforms),
          slots_(std::uint64_t(problem.frames) * problem.max_actions),
          key_(std::uint32_t(schedule.seed), std::uint32_t(schedule.seed >> 32)),
          trace_reach_(kernel::ql_trace_reach(schedule.gamma * schedule.lambda, schedule.trace_cut, problem.frames)) {
        check_memory();
        count_upload(sizeof(float) * (problem.start.size() + problem.original.size() + problem.action_values.size()) +
                     sizeof(std::uint32_t) * problem.action_counts.size());
        tables_.assign(learners_ * slots_, 0.0f);
        paths_.resize(learners_ * problem.frames);
        errors_.resize(std::size_t(schedule.learned_iterations()) * learners_);
        if (!schedule.start_q_tables.empty()) {
            for_each_q_value([&](float& q, std::uint64_t padded) { q = schedule.start_q_tables[padded]; });
            count_upload(schedule.start_q_tables.size_bytes());
        }
    }

private:
    // The session's tables, paths and errors live in host memory for the whole run: refused up front where they
    // cannot fit beside what the caller holds for the run already (its results), by QL's rule for the two together.
    void check_memory() const {
        const std::uint64_t held = schedule().host_bytes_held;
        const std::uint64_t needed =
            learners_ * (slots_ + problem_.frames + schedule().learned_iterations()) * sizeof(float);
        check_ql_host_memory(held + needed, "the Q tables of " + std::to_string(schedule().characters) +
                                                " characters and the " + std::to_string(held) +
                                                " bytes held for their results");
    }

    // Learner `id`'s view of the session's memory: its table holds frames x its own actions, frame-major, at the
    // start of its block of frames x max_actions floats.
    kernel::QlLearner learner(std::uint64_t id) {
        const std::uint32_t transform = std::uint32_t(id % problem_.transforms);
        return {tables_.data() + id * slots_,
                paths_.data() + id * problem_.frames,
                problem_.original.data() + transform,
                problem_.transforms,
                problem_.action_values.data() + std::size_t(transform) * problem_.max_actions,
                problem_.action_counts[transform],
                problem_.frames,
                problem_.start[transform]};
    }

    // Calls copy(Q value in the session, its index in [character][transform][frame][max_actions]) for every
    // action of every learner; the padding past a transformation's actions is not visited.
    template <typename Copy>
    void for_each_q_value(Copy copy) {
        for (std::uint64_t id = 0; id < learners_; ++id) {
            const kernel::QlLearner view = learner(id);
            for (std::uint64_t s = 0; s < problem_.frames; ++s)
                for (std::uint64_t a = 0; a < view.actions; ++a)
                    copy(view.q[s * view.actions + a], id * slots_ + s * problem_.max_actions + a);
        }
    }

    // Each learner learns in a worker's own table and path, copied from and back to the session's blocks once
    // per call: learning in place in the session's blocks is slower (GCC 12 spills the greedy scan's loop state
    // to the stack there; measured: bench/results/README.md, History), and 4 KB a learner is nothing beside its
    // 40 episodes an iteration.
    double learn_iterations(std::uint32_t first, std::uint32_t end) override {
        const QlSchedule& schedule = this->schedule();
        const std::uint32_t transforms = problem_.transforms, characters = schedule.characters, frames = problem_.frames;
        const auto start = std::chrono::steady_clock::now();
        threads_.parallel_for(learners_, [&](std::uint64_t begin, std::uint64_t end_id) {
            std::vector<float> q(slots_);
            std::vector<std::uint32_t> path(frames);
            for (std::uint64_t id = begin; id < end_id; ++id) {
                const std::uint32_t character = std::uint32_t(id / transforms), transform = std::uint32_t(id % transforms);
                kernel::QlLearner view = learner(id);
                std::copy_n(view.q, std::size_t(frames) * view.actions, q.begin());
                view.q = q.data();
                view.path = path.data();
                for (std::uint32_t i = first; i < end; ++i) {
                    const float epsilon = kernel::ql_epsilon(i, schedule.iterations, schedule.epsilon_first,
                                                             schedule.epsilon_last);
                    for (std::uint32_t step = 0; step < schedule.steps; ++step) {
                        kernel::ql_episode(view, key_, i * schedule.steps + step, character, transform, epsilon,
                                           schedule.alpha, schedule.gamma, schedule.lambda, trace_reach_);
                    }
                    const std::size_t row = std::size_t(i - schedule.first_iteration) * transforms + transform;
                    errors_[row * characters + character] = kernel::ql_greedy_rollout(view);
                }
                std::copy_n(q.begin(), std::size_t(frames) * view.actions, tables_.begin() + std::ptrdiff_t(id * slots_));
                std::copy(path.begin(), path.end(), paths_.begin() + std::ptrdiff_t(id * frames));
            }
        });
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }

    std::vector<float> read_learner_errors(std::uint32_t first, std::uint32_t end) override {
        const std::uint32_t row = first - schedule().first_iteration;
        std::vector<float> errors(errors_.begin() + std::ptrdiff_t(row * learners_),
                                  errors_.begin() + std::ptrdiff_t((row + end - first) * learners_));
        count_download(errors.size() * sizeof(float));
        return errors;
    }

    // The paths hold the last roll-out's actions: the greedy policy.
    std::vector<std::uint32_t> read_policies() override {
        count_download(paths_.size() * sizeof(std::uint32_t));
        return paths_;
    }

    std::vector<float> read_q_tables() override {
        std::vector<float> padded(learners_ * slots_, 0.0f);
        for_each_q_value([&](float& q, std::uint64_t index) { padded[index] = q; });
        count_download(padded.size() * sizeof(float));
        return padded;
    }

    ThreadPool& threads_;
    const QlProblem problem_;
    const std::uint64_t learners_, slots_;
    const glm::uvec2 key_;
    const std::uint32_t trace_reach_;
    std::vector<float> tables_;          // [learner][frame][its actions], blocks of frames x max_actions
    std::vector<std::uint32_t> paths_;   // [learner][frame]: an episode's trace list, then the roll-out's actions
    std::vector<float> errors_;          // [iteration - first_iteration][transform][character]
};

}  // namespace

std::unique_ptr<QlSession> start_ql_on_cpu(ThreadPool& threads, const QlProblem& problem, const QlSchedule& schedule) {
    return std::make_unique<CpuQlSession>(threads, problem, schedule);
}

}  // namespace pe
