// Backend::learn_ql on a Vulkan device (shaders/ql.comp), through a session that keeps every learner's state in
// device memory for the run: each call (advance) is one submit of its iterations of every character (several
// where the work passes a watchdog's budget), and nothing goes back to the host unless read (a checkpoint, the
// end).
//
// Why the run is sliced into several dispatches: llvmpipe (lavapipe) ends every shader invocation's loops after
// 65535 loop iterations in total (LP_MAX_TGSI_LOOP_ITERATIONS, "shared between every loop in a shader"), silently:
// the invocation just stops learning. A 20 x 40-episode run of a 40-action learner takes ~10^6. So each dispatch
// runs as many frames of the iteration's episodes and roll-out as fit a budget below that limit, the Q tables stay
// in device memory between dispatches, and a barrier orders them. Where one episode is longer than the budget (a
// few hundred frames) a dispatch ends inside it, and the learner's place in it (kernels/ql.h: QlEpisodeState and
// the path so far) waits in a buffer for the next. On other devices the slices only bound each dispatch's duration.
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <string>
#include <vector>

#include "../errors.hpp"
#include "ql_learners.hpp"
#include "../kernel_math.hpp"
#include "../vulkan/context.hpp"

namespace pe::spirv {
extern const std::span<const std::uint32_t> ql;
}  // namespace pe::spirv

namespace pe {
namespace {

// kernels/dispatch.h: scalars only, so std430 and C++ agree; within the 128 bytes every device offers.
using Push = kernel::QlPush;
static_assert(sizeof(Push) <= 128, "ql.comp's push block exceeds the guaranteed maxPushConstantsSize");

const vk::Shader kShader{"ql.comp", spirv::ql, 6, sizeof(Push)};

// Loop iterations one invocation may spend in a dispatch: lavapipe's 65535, less a margin.
const std::uint64_t kLoopBudget = 60000;

// A desktop GPU's watchdog ends a submit that runs more than a few seconds (Windows' TDR: 2 s), and a fence wait
// past 600 s reads as a hung device; so an advance is split into submits of at most this much work, loop
// iterations summed over every learner (each slice counted at kLoopBudget), which a GPU runs in a fraction of a
// second. Test seam: POPENGINE_VULKAN_SUBMIT_WORK lowers it, so that a small run takes several submits.
std::uint64_t submit_work_budget() {
    const std::uint64_t budget = std::uint64_t(1) << 33;
    const char* value = std::getenv("POPENGINE_VULKAN_SUBMIT_WORK");
    return value && *value ? std::min<std::uint64_t>(budget, std::strtoull(value, nullptr, 10)) : budget;
}

// A place in an iteration: steps 0..steps-1 are its episodes, step `steps` its roll-out (shaders/ql.comp).
struct Position {
    std::uint32_t step = 0, frame = 0;
    bool operator==(const Position&) const = default;
};

// One dispatch's share of an iteration: positions [first, end).
struct Slice {
    Position first, end;
};

// A dispatch that zeroes the tables' rows (frames) [first, end) before a run that is given no tables.
struct RowRange {
    std::uint32_t first = 0, end = 0;
};

// How a batch is cut: `lanes` learners (characters of one transformation) per workgroup; chunks of characters small
// enough for every binding and the workgroup count; each iteration into slices that fit the loop budget.
struct Plan {
    std::uint32_t lanes = 0;
    std::uint32_t chunk_characters = 0;
    std::uint32_t trace_reach = 0;
    std::vector<RowRange> zeroing;   // empty where the run is given its tables
    std::vector<Slice> slices;       // of every iteration
    bool splits_episodes = false;    // a slice ends inside an episode or roll-out: states are kept
};

std::uint64_t workgroups(const QlProblem& problem, std::uint64_t characters, std::uint32_t lanes) {
    return problem.transforms * ((characters + lanes - 1) / lanes);
}
std::uint64_t table_bytes(const QlProblem& problem, std::uint64_t characters, std::uint32_t lanes) {
    return workgroups(problem, characters, lanes) * lanes * problem.frames * problem.max_actions * 4;
}
std::uint64_t error_bytes(const QlProblem& problem, const QlSchedule& schedule, std::uint64_t characters) {
    return characters * schedule.learned_iterations() * problem.transforms * 4;
}
std::uint64_t policy_bytes(const QlProblem& problem, std::uint64_t characters) {
    return characters * problem.transforms * problem.frames * 4;
}
// shaders/ql.comp's States: a QlEpisodeState and the path per learner, where episodes are split.
std::uint64_t state_bytes(const QlProblem& problem, std::uint64_t characters, bool splits) {
    return splits ? characters * problem.transforms * (4 + problem.frames) * 4 : 16;
}

// Upper bounds of the loop iterations shaders/ql.comp and kernels/ql.h spend per invocation.
class LoopCost {
public:
    LoopCost(const QlProblem& problem, std::uint32_t trace_reach)
        : frames_(problem.frames), actions_(problem.max_actions), reach_(trace_reach) {
        for (std::uint32_t f = 0; f < frames_; ++f) episode_ += frame(f);
    }
    // Frame f of an episode: its loop turn, the greedy scan of the next frame and the trace walk (min(f + 1,
    // reach) frames), plus at frame 0 the first greedy scan and the slice's loop turn for the episode.
    std::uint64_t frame(std::uint32_t f) const {
        return 1 + actions_ + std::min<std::uint64_t>(f + 1, reach_) + (f == 0 ? 1 + actions_ : 0);
    }
    std::uint64_t rollout_frame(std::uint32_t f) const { return 1 + actions_ + (f == 0 ? 1 : 0); }
    std::uint64_t largest_frame() const { return std::max({frame(0), frame(frames_ - 1), rollout_frame(0)}); }
    std::uint64_t episode() const { return episode_; }
    std::uint64_t rollout() const { return std::uint64_t(frames_) * (1 + actions_) + 1; }
    // Every slice: loading and saving a state's path, writing the policy, the last loop test.
    std::uint64_t overhead() const { return 3 * std::uint64_t(frames_) + 1; }
    std::uint64_t zero_row() const { return 1 + actions_; }

private:
    std::uint64_t frames_, actions_, reach_, episode_ = 0;
};

// An iteration cut into slices of at most kLoopBudget loop iterations: whole episodes where they fit, else frame
// by frame. Throws ResourceError where not even one frame fits a slice.
std::vector<Slice> slices_of_iteration(const LoopCost& cost, const QlProblem& problem, std::uint32_t steps) {
    const std::uint32_t frames = problem.frames;
    if (cost.overhead() + cost.largest_frame() > kLoopBudget) {
        throw ResourceError("ql: one frame of " + std::to_string(frames) + " frames x " +
                            std::to_string(problem.max_actions) + " actions exceeds the " + std::to_string(kLoopBudget) +
                            " loop iterations a dispatch may run (lavapipe ends longer loops)");
    }
    const std::uint64_t budget = kLoopBudget - cost.overhead();
    std::vector<Slice> slices;
    const Position end{steps + 1, 0};
    Position at;
    while (!(at == end)) {
        Slice slice{at, at};
        std::uint64_t used = 0;
        while (!(at == end)) {
            if (at.frame == 0 && at.step < steps && used + cost.episode() <= budget) {
                const std::uint64_t episodes = std::min<std::uint64_t>((budget - used) / cost.episode(), steps - at.step);
                at.step += std::uint32_t(episodes);
                used += episodes * cost.episode();
                continue;
            }
            if (at.frame == 0 && at.step == steps && used + cost.rollout() <= budget) {
                at = end;
                break;
            }
            const std::uint64_t next = at.step < steps ? cost.frame(at.frame) : cost.rollout_frame(at.frame);
            if (used + next > budget) break;
            used += next;
            at = at.frame + 1 == frames ? Position{at.step + 1, 0} : Position{at.step, at.frame + 1};
        }
        slice.end = at;
        slices.push_back(slice);
    }
    return slices;
}

Plan plan_for(const vk::DeviceInfo& info, const QlProblem& problem, const QlSchedule& schedule) {
    Plan plan;
    plan.trace_reach = kernel::ql_trace_reach(schedule.gamma * schedule.lambda, schedule.trace_cut, problem.frames);
    const LoopCost cost(problem, plan.trace_reach);
    plan.slices = slices_of_iteration(cost, problem, schedule.steps);
    for (const Slice& slice : plan.slices) plan.splits_episodes |= slice.end.frame != 0;
    if (schedule.start_q_tables.empty()) {
        const std::uint32_t rows = std::uint32_t((kLoopBudget - 1) / (cost.zero_row() + 1));
        for (std::uint32_t first = 0; first < problem.frames; first += rows)
            plan.zeroing.push_back({first, std::min(first + rows, problem.frames)});
    }
    // One subgroup per workgroup: its lanes read one frame's actions of their tables as consecutive addresses.
    plan.lanes = std::clamp<std::uint32_t>(info.subgroup_size ? info.subgroup_size : 8, 1, 64);
    plan.lanes = std::min(plan.lanes, info.max_workgroup_invocations);

    const std::uint64_t range = info.max_storage_buffer_range;
    std::uint64_t chunk = schedule.characters;
    chunk = std::min<std::uint64_t>(chunk, std::uint64_t(info.max_workgroup_count_x / problem.transforms) * plan.lanes);
    chunk = std::min<std::uint64_t>(chunk, range / table_bytes(problem, plan.lanes, plan.lanes) * plan.lanes);
    chunk = std::min<std::uint64_t>(chunk, range / error_bytes(problem, schedule, 1));
    chunk = std::min<std::uint64_t>(chunk, range / policy_bytes(problem, 1));
    if (plan.splits_episodes) chunk = std::min<std::uint64_t>(chunk, range / state_bytes(problem, 1, true));
    if (chunk < schedule.characters) chunk -= chunk % plan.lanes;
    if (chunk == 0) {
        throw ResourceError("ql: not one workgroup of characters fits the device's binding limit of " +
                            std::to_string(range) + " bytes");
    }
    plan.chunk_characters = std::uint32_t(chunk);

    std::uint64_t device_bytes = (problem.start.size() + problem.original.size() + problem.action_values.size() +
                                  problem.action_counts.size()) * 4;
    for (std::uint64_t first = 0; first < schedule.characters; first += chunk) {
        const std::uint64_t characters = std::min<std::uint64_t>(chunk, schedule.characters - first);
        device_bytes += table_bytes(problem, characters, plan.lanes) + error_bytes(problem, schedule, characters) +
                        policy_bytes(problem, characters) + state_bytes(problem, characters, plan.splits_episodes);
    }
    if (device_bytes > info.device_local_bytes) {
        throw ResourceError("ql: " + std::to_string(schedule.characters) + " characters need " +
                            std::to_string(device_bytes) + " bytes of device memory; the device '" + info.name +
                            "' has " + std::to_string(info.device_local_bytes));
    }
    return plan;
}

struct Chunk {
    std::uint32_t first_character = 0, characters = 0;
    vk::Buffer tables, errors, policies, states;
};

// The problem on the device: start, original and action values as floats in one buffer, the counts in another.
struct DeviceProblem {
    vk::Buffer floats, counts;
};

DeviceProblem upload_problem(vk::Context& context, const QlProblem& problem) {
    std::vector<float> floats = problem.start;
    floats.insert(floats.end(), problem.original.begin(), problem.original.end());
    floats.insert(floats.end(), problem.action_values.begin(), problem.action_values.end());
    DeviceProblem device{vk::Buffer(context, floats.size() * 4, vk::MemoryUse::upload),
                         vk::Buffer(context, problem.action_counts.size() * 4, vk::MemoryUse::upload)};
    context.upload(device.floats, 0, floats.data(), device.floats.size());
    context.upload(device.counts, 0, problem.action_counts.data(), device.counts.size());
    return device;
}

std::vector<Chunk> allocate_chunks(vk::Context& context, const Plan& plan, const QlProblem& problem,
                                   const QlSchedule& schedule) {
    std::vector<Chunk> chunks;
    for (std::uint32_t first = 0; first < schedule.characters; first += plan.chunk_characters) {
        Chunk& chunk = chunks.emplace_back();
        chunk.first_character = first;
        chunk.characters = std::min(plan.chunk_characters, schedule.characters - first);
        // Tables are read only when asked (a checkpoint, the end): device-local, through staging where the
        // host cannot map it.
        chunk.tables = vk::Buffer(context, table_bytes(problem, chunk.characters, plan.lanes), vk::MemoryUse::device);
        chunk.errors = vk::Buffer(context, error_bytes(problem, schedule, chunk.characters), vk::MemoryUse::readback);
        chunk.policies = vk::Buffer(context, policy_bytes(problem, chunk.characters), vk::MemoryUse::readback);
        chunk.states = vk::Buffer(context, state_bytes(problem, chunk.characters, plan.splits_episodes), vk::MemoryUse::device);
    }
    return chunks;
}

// One dispatch over every chunk, after a barrier: it orders the dispatch after every earlier one, of this
// submit or of the session's earlier submits.
void dispatch_chunks(vk::Sequence& sequence, const vk::Pipeline& pipeline, const Plan& plan, const QlProblem& problem,
                     const DeviceProblem& device, const std::vector<Chunk>& chunks, Push push) {
    sequence.barrier();
    for (const Chunk& chunk : chunks) {
        push.first_character = chunk.first_character;
        push.characters = chunk.characters;
        const vk::BufferRange bindings[] = {{&device.floats}, {&device.counts}, {&chunk.tables},
                                            {&chunk.errors},  {&chunk.policies}, {&chunk.states}};
        sequence.dispatch(pipeline, bindings, &push, std::uint32_t(workgroups(problem, chunk.characters, plan.lanes)));
    }
}

// Calls copy(tiled index, index in [character][transform][frame][max_actions]) for every Q value of a chunk's
// lane-interleaved workgroups. Slots past a transformation's actions are neither read nor written by the shader:
// they stay the zero padding.
template <typename Copy>
void for_each_q_value(const Chunk& chunk, const QlProblem& problem, std::uint32_t lanes, Copy copy) {
    const std::uint64_t frames = problem.frames, transforms = problem.transforms, actions = problem.max_actions;
    const std::uint64_t first_learner = std::uint64_t(chunk.first_character) * transforms;
    const std::uint64_t blocks = (chunk.characters + lanes - 1) / lanes;
    for (std::uint32_t c = 0; c < chunk.characters; ++c) {
        for (std::uint32_t t = 0; t < transforms; ++t) {
            const std::uint64_t group = t * blocks + c / lanes;
            const std::uint64_t table = (first_learner + std::uint64_t(c) * transforms + t) * frames * actions;
            for (std::uint64_t s = 0; s < frames; ++s) {
                for (std::uint64_t a = 0; a < problem.action_counts[t]; ++a) {
                    const std::uint64_t slot = s * actions + a;
                    copy((group * frames * actions + slot) * lanes + c % lanes, table + slot);
                }
            }
        }
    }
}

// The learners of a run on the device: the problem, tables, errors, policies and episode states are uploaded or
// allocated once, with the pipeline, and stay for the session; each advance() is one submit of its iterations'
// slices, and only the reads download anything.
class VulkanQlSession final : public QlSession {
public:
    VulkanQlSession(vk::Context& context, const QlProblem& problem, const QlSchedule& schedule)
        : QlSession(schedule),
          context_(context),
          problem_(problem),
          plan_(plan_for(context.device_info(), problem, schedule)),
          device_(upload_problem(context, problem)),
          chunks_(allocate_chunks(context, plan_, problem, schedule)),
          pipeline_(context.pipeline(kShader, {plan_.lanes, problem.frames, problem.transforms, problem.max_actions})) {
        count_upload(device_.floats.size() + device_.counts.size());
        if (!schedule.start_q_tables.empty()) upload_start_tables(schedule.start_q_tables);
    }

private:
    // The push constants every dispatch of the session shares. Errors are indexed from the session's first
    // iteration, so the errors buffer holds every iteration learned so far.
    Push shared_push() const {
        const QlSchedule& s = schedule();
        return {.key_low = std::uint32_t(s.seed), .key_high = std::uint32_t(s.seed >> 32), .steps = s.steps,
                .alpha = s.alpha, .gamma = s.gamma, .lambda = s.lambda, .trace_reach = plan_.trace_reach,
                .first_iteration = s.first_iteration};
    }

    // A run given no tables starts from Q = 0: the zeroing goes into the first submit that uses the tables (the
    // first advance, whose learning time then holds one store per Q value, or a read before it), so that a
    // one-shot learn_ql is one submit.
    // Returns whether it recorded any: the caller marks the tables zeroed once that submit has run.
    bool record_zeroing(vk::Sequence& sequence) {
        if (zeroed_) return false;
        for (const RowRange& rows : plan_.zeroing) {
            Push zero = shared_push();
            zero.first_frame = rows.first;
            zero.end_frame = rows.end;
            zero.flags = kernel::QL_ZERO_ROWS;
            dispatch_chunks(sequence, pipeline_, plan_, problem_, device_, chunks_, zero);
        }
        return true;
    }

    // The start tables into each chunk's lane-interleaved workgroups.
    void upload_start_tables(std::span<const float> start_q_tables) {
        for (Chunk& chunk : chunks_) {
            std::vector<float> tiled(chunk.tables.size() / 4, 0.0f);
            for_each_q_value(chunk, problem_, plan_.lanes,
                             [&](std::uint64_t tile, std::uint64_t q) { tiled[tile] = start_q_tables[q]; });
            context_.upload(chunk.tables, 0, tiled.data(), chunk.tables.size());
            count_upload(chunk.tables.size());
        }
    }

    // Every slice of iterations [first, end), in submits of at most submit_work_budget() each (at least a slice):
    // the tables and episode states stay in device memory between them, and each dispatch's barrier orders it
    // after the last submit's, so the results are those of one submit.
    double learn_iterations(std::uint32_t first, std::uint32_t end) override {
        auto sequence = std::make_unique<vk::Sequence>(context_);
        bool zeroes = record_zeroing(*sequence);
        const QlSchedule& schedule = this->schedule();
        const std::uint64_t slice_work = kLoopBudget * schedule.characters * problem_.transforms;
        const std::uint64_t budget = submit_work_budget();
        std::uint64_t work = 0;
        double seconds = 0;
        Push push = shared_push();
        for (std::uint32_t i = first; i < end; ++i) {
            push.iteration = i;
            push.epsilon = kernel::ql_epsilon(i, schedule.iterations, schedule.epsilon_first, schedule.epsilon_last);
            for (const Slice& slice : plan_.slices) {
                if (work > 0 && work + slice_work > budget) {
                    seconds += run_submit(*sequence, zeroes);
                    sequence = std::make_unique<vk::Sequence>(context_);
                    zeroes = false;
                    work = 0;
                }
                push.first_step = slice.first.step;
                push.first_frame = slice.first.frame;
                push.end_step = slice.end.step;
                push.end_frame = slice.end.frame;
                dispatch_chunks(*sequence, pipeline_, plan_, problem_, device_, chunks_, push);
                work += slice_work;
            }
        }
        return seconds + run_submit(*sequence, zeroes);
    }

    // Runs one submit, counting its device time; returns its wall seconds.
    double run_submit(vk::Sequence& sequence, bool zeroes) {
        const auto start = std::chrono::steady_clock::now();
        sequence.run();
        if (zeroes) zeroed_ = true;
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (auto ns = sequence.last_run_device_ns()) add_device_seconds(*ns * 1e-9);
        return seconds;
    }

    // Chunks are whole characters: errors interleave by (iteration, transform), and the rows of iterations
    // [first, end) are one range of each chunk's buffer.
    std::vector<float> read_learner_errors(std::uint32_t first, std::uint32_t end) override {
        const std::size_t first_row = std::size_t(first - schedule().first_iteration) * problem_.transforms;
        const std::size_t rows = std::size_t(end - first) * problem_.transforms;
        const std::uint32_t characters = schedule().characters;
        std::vector<float> errors(rows * characters);
        for (const Chunk& chunk : chunks_) {
            std::vector<float> staging(rows * chunk.characters);
            context_.download(chunk.errors, first_row * chunk.characters * 4, staging.data(), staging.size() * 4);
            count_download(staging.size() * 4);
            for (std::size_t row = 0; row < rows; ++row) {
                std::copy_n(staging.begin() + row * chunk.characters, chunk.characters,
                            errors.begin() + row * characters + chunk.first_character);
            }
        }
        return errors;
    }

    // Chunks are whole characters: policies concatenate.
    std::vector<std::uint32_t> read_policies() override {
        std::vector<std::uint32_t> policies(std::size_t(schedule().characters) * problem_.transforms * problem_.frames);
        for (const Chunk& chunk : chunks_) {
            const std::uint64_t first_learner = std::uint64_t(chunk.first_character) * problem_.transforms;
            context_.download(chunk.policies, 0, policies.data() + first_learner * problem_.frames, chunk.policies.size());
            count_download(chunk.policies.size());
        }
        return policies;
    }

    std::vector<float> read_q_tables() override {
        if (!zeroed_) {
            vk::Sequence sequence(context_);
            record_zeroing(sequence);
            sequence.run();
            zeroed_ = true;
        }
        std::vector<float> tables(std::size_t(schedule().characters) * problem_.transforms * problem_.frames *
                                      problem_.max_actions, 0.0f);
        for (const Chunk& chunk : chunks_) {
            std::vector<float> staging(chunk.tables.size() / 4);
            context_.download(chunk.tables, 0, staging.data(), chunk.tables.size());
            count_download(chunk.tables.size());
            for_each_q_value(chunk, problem_, plan_.lanes, [&](std::uint64_t tile, std::uint64_t q) { tables[q] = staging[tile]; });
        }
        return tables;
    }

    vk::Context& context_;
    const QlProblem problem_;
    const Plan plan_;
    const DeviceProblem device_;
    std::vector<Chunk> chunks_;
    const vk::Pipeline& pipeline_;
    bool zeroed_ = plan_.zeroing.empty();   // the tables hold their start values
};

}  // namespace

std::unique_ptr<QlSession> start_ql_on_vulkan(vk::Context& context, const QlProblem& problem,
                                              const QlSchedule& schedule) {
    return std::make_unique<VulkanQlSession>(context, problem, schedule);
}

}  // namespace pe
