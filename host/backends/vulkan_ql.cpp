// Backend::learn_ql on a Vulkan device (shaders/ql.comp): a whole run (every iteration of every character) is one submit, and nothing
// goes back to the host until it is done.
//
// Why the run is sliced into several dispatches: llvmpipe (lavapipe) ends every shader invocation's loops after
// 65535 loop iterations in total (LP_MAX_TGSI_LOOP_ITERATIONS, "shared between every loop in a shader"), silently:
// the invocation just stops learning. A 20 x 40-episode run of a 40-action learner takes ~10^6. So each dispatch
// runs as many episodes as fit a budget below that limit, the Q tables stay in device memory between dispatches,
// and a barrier orders them. On other devices the slices only bound each dispatch's duration.
#include <algorithm>
#include <chrono>
#include <string>

#include "errors.hpp"
#include "backends/ql_learners.hpp"
#include "kernel_math.hpp"
#include "vulkan/context.hpp"

namespace pe::spirv {
extern const std::span<const std::uint32_t> ql;
}  // namespace pe::spirv

namespace pe {
namespace {

// Laid out as shaders/ql.comp declares it (std430: scalars packed in order).
struct Push {
    std::uint32_t key_low, key_high;
    std::uint32_t first_character, characters;
    std::uint32_t iteration, steps, first_step, episodes;
    float alpha, gamma, lambda, epsilon;
    std::uint32_t flags;
    std::uint32_t trace_reach, first_iteration;
};
const std::uint32_t kZeroTables = 1, kRollOut = 2;

const vk::Shader kShader{"ql.comp", spirv::ql, 5, sizeof(Push)};

// Loop iterations one invocation may spend in a dispatch: lavapipe's 65535, less a margin.
const std::uint64_t kLoopBudget = 60000;

// How a batch is cut: `lanes` learners (characters of one transformation) per workgroup; chunks of characters small
// enough for every binding and the workgroup count; slices of at most `episodes_per_slice` episodes.
struct Plan {
    std::uint32_t lanes = 0;
    std::uint32_t chunk_characters = 0;
    std::uint32_t episodes_per_slice = 0;
    std::uint32_t trace_reach = 0;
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

// Upper bounds of the loop iterations of shaders/ql.comp and kernels/ql.h, per invocation.
std::uint32_t episodes_per_slice(const QlProblem& problem, const QlSchedule& schedule, std::uint64_t trace_reach) {
    const std::uint64_t frames = problem.frames, actions = problem.max_actions;
    const std::uint64_t scans = frames * actions;                 // a greedy action per frame
    // Frame f's update walks back min(f + 1, trace_reach) frames.
    const std::uint64_t walks = trace_reach * (trace_reach + 1) / 2 + (frames - trace_reach) * trace_reach;
    const std::uint64_t episode = 1 + frames + scans + walks;
    const std::uint64_t fixed = (scans + frames) + (frames + scans + frames);   // zeroing; roll-out and policy
    if (fixed + episode > kLoopBudget) {
        throw ResourceError("ql: one episode of " + std::to_string(frames) + " frames x " + std::to_string(actions) +
                            " actions exceeds the " + std::to_string(kLoopBudget) +
                            " loop iterations a dispatch may run (lavapipe ends longer loops)");
    }
    return std::uint32_t(std::min<std::uint64_t>((kLoopBudget - fixed) / episode, schedule.steps));
}

Plan plan_for(const vk::DeviceInfo& info, const QlProblem& problem, const QlSchedule& schedule) {
    Plan plan;
    plan.trace_reach = kernel::ql_trace_reach(schedule.gamma * schedule.lambda, schedule.trace_cut, problem.frames);
    plan.episodes_per_slice = episodes_per_slice(problem, schedule, plan.trace_reach);
    // One subgroup per workgroup: its lanes read one frame's actions of their tables as consecutive addresses.
    plan.lanes = std::clamp<std::uint32_t>(info.subgroup_size ? info.subgroup_size : 8, 1, 64);
    plan.lanes = std::min(plan.lanes, info.max_workgroup_invocations);

    const std::uint64_t range = info.max_storage_buffer_range;
    std::uint64_t chunk = schedule.characters;
    chunk = std::min<std::uint64_t>(chunk, std::uint64_t(info.max_workgroup_count_x / problem.transforms) * plan.lanes);
    chunk = std::min<std::uint64_t>(chunk, range / table_bytes(problem, plan.lanes, plan.lanes) * plan.lanes);
    chunk = std::min<std::uint64_t>(chunk, range / error_bytes(problem, schedule, 1));
    chunk = std::min<std::uint64_t>(chunk, range / policy_bytes(problem, 1));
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
                        policy_bytes(problem, characters);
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
    vk::Buffer tables, errors, policies;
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
        chunk.tables = vk::Buffer(context, table_bytes(problem, chunk.characters, plan.lanes),
                                  schedule.keep_q_tables ? vk::MemoryUse::readback : vk::MemoryUse::device);
        chunk.errors = vk::Buffer(context, error_bytes(problem, schedule, chunk.characters), vk::MemoryUse::readback);
        chunk.policies = vk::Buffer(context, policy_bytes(problem, chunk.characters), vk::MemoryUse::readback);
    }
    return chunks;
}

// Every slice of every iteration, each over every chunk, a barrier between slices.
void record_learning(vk::Sequence& sequence, const vk::Pipeline& pipeline, const Plan& plan, const QlProblem& problem,
                     const QlSchedule& schedule, const DeviceProblem& device, const std::vector<Chunk>& chunks) {
    for (std::uint32_t i = schedule.first_iteration; i < schedule.end_iteration; ++i) {
        const float epsilon = kernel::ql_epsilon(i, schedule.iterations, schedule.epsilon_first, schedule.epsilon_last);
        for (std::uint32_t first_step = 0; first_step < schedule.steps; first_step += plan.episodes_per_slice) {
            const std::uint32_t episodes = std::min(plan.episodes_per_slice, schedule.steps - first_step);
            const bool first_slice = i == schedule.first_iteration && first_step == 0;
            const std::uint32_t flags = (first_slice && schedule.start_q_tables.empty() ? kZeroTables : 0) |
                                        (first_step + episodes == schedule.steps ? kRollOut : 0);
            if (!first_slice) sequence.barrier();
            for (const Chunk& chunk : chunks) {
                const Push push{std::uint32_t(schedule.seed), std::uint32_t(schedule.seed >> 32), chunk.first_character,
                                chunk.characters, i, schedule.steps, first_step, episodes,
                                schedule.alpha, schedule.gamma, schedule.lambda, epsilon, flags,
                                plan.trace_reach, schedule.first_iteration};
                const vk::BufferRange bindings[] = {{&device.floats}, {&device.counts}, {&chunk.tables},
                                                    {&chunk.errors}, {&chunk.policies}};
                sequence.dispatch(pipeline, bindings, &push,
                                  std::uint32_t(workgroups(problem, chunk.characters, plan.lanes)));
            }
        }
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

// The schedule's start tables into each chunk's lane-interleaved workgroups.
void upload_start_tables(vk::Context& context, std::vector<Chunk>& chunks, const QlProblem& problem,
                         const QlSchedule& schedule, std::uint32_t lanes) {
    for (Chunk& chunk : chunks) {
        std::vector<float> tiled(chunk.tables.size() / 4, 0.0f);
        for_each_q_value(chunk, problem, lanes, [&](std::uint64_t tile, std::uint64_t q) {
            tiled[tile] = schedule.start_q_tables[q];
        });
        context.upload(chunk.tables, 0, tiled.data(), chunk.tables.size());
    }
}

// Chunks are whole characters: policies concatenate, errors interleave by (iteration, transform).
void read_chunk(vk::Context& context, const Chunk& chunk, const QlProblem& problem, const QlSchedule& schedule,
                std::uint32_t lanes, QlLearned& learned) {
    std::vector<float> staging(chunk.errors.size() / 4);
    context.download(chunk.errors, 0, staging.data(), chunk.errors.size());
    for (std::uint32_t row = 0; row < schedule.learned_iterations() * problem.transforms; ++row) {
        std::copy_n(staging.begin() + std::size_t(row) * chunk.characters, chunk.characters,
                    learned.learner_errors.begin() + std::size_t(row) * schedule.characters + chunk.first_character);
    }
    const std::uint64_t first_learner = std::uint64_t(chunk.first_character) * problem.transforms;
    context.download(chunk.policies, 0, learned.policies.data() + first_learner * problem.frames, chunk.policies.size());
    if (!schedule.keep_q_tables) return;
    staging.resize(chunk.tables.size() / 4);
    context.download(chunk.tables, 0, staging.data(), chunk.tables.size());
    for_each_q_value(chunk, problem, lanes, [&](std::uint64_t tile, std::uint64_t q) { learned.q_tables[q] = staging[tile]; });
}

}  // namespace

QlLearned learn_ql_on_vulkan(vk::Context& context, const QlProblem& problem, const QlSchedule& schedule) {
    const Plan plan = plan_for(context.device_info(), problem, schedule);
    const DeviceProblem device = upload_problem(context, problem);
    std::vector<Chunk> chunks = allocate_chunks(context, plan, problem, schedule);
    if (!schedule.start_q_tables.empty()) upload_start_tables(context, chunks, problem, schedule, plan.lanes);
    const vk::Pipeline& pipeline =
        context.pipeline(kShader, {plan.lanes, problem.frames, problem.transforms, problem.max_actions});
    vk::Sequence sequence(context);
    record_learning(sequence, pipeline, plan, problem, schedule, device, chunks);

    const auto start = std::chrono::steady_clock::now();
    sequence.run();
    QlLearned learned;
    learned.learn_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (auto ns = sequence.last_run_device_ns()) learned.device_seconds = *ns * 1e-9;

    const std::uint64_t learners = std::uint64_t(schedule.characters) * problem.transforms;
    learned.learner_errors.resize(std::size_t(schedule.learned_iterations()) * learners);
    learned.policies.resize(learners * problem.frames);
    if (schedule.keep_q_tables) learned.q_tables.assign(learners * problem.frames * problem.max_actions, 0.0f);
    for (const Chunk& chunk : chunks) read_chunk(context, chunk, problem, schedule, plan.lanes, learned);
    return learned;
}

}  // namespace pe
