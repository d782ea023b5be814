// Q-learning: a hand-computed Watkins Q(lambda) toy on both backends, trace cutting against a full-table
// reference implementation, CPU == Vulkan, convergence, determinism, bad input and the CLI.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "backend.hpp"
#include "errors.hpp"
#include "kernel_math.hpp"
#include "ql/ql.hpp"
#include "test_support.hpp"

namespace {

using pe::ql::Config;
using pe::ql::Result;

using pe::test::both_backends;

// Two frames of one transformation, both originals 1, starting at 0; actions add 0 or 1.
pe::motion::Reference two_state_toy() {
    return {{"Toy.Xrotation"}, {0.0f}, 2, {1.0f, 1.0f}};
}

Config toy_config() {
    Config config;
    config.iterations = 1;
    config.steps = 3;
    config.alpha = 0.5f;
    config.gamma = 0.5f;
    config.lambda = 0.5f;   // gamma * lambda = 0.25: every number below is exact in binary
    config.epsilon_first = 0.0f;
    config.epsilon_last = 0.0f;
    config.action_values = {{0.0f, 1.0f}};
    config.keep_q_tables = true;
    return config;
}

// Greedy throughout (epsilon 0), ties to action 0. Q(s, a) starts 0; Q += alpha * delta * E, E = (gamma*lambda)^age.
// Episode 1: s0 takes a0 (tie): learned 0, r = -1; s1's greedy a0, max 0: delta = -1 + 0.5*0 - 0 = -1,
//            Q(0,0) = -0.5. s1 takes a0: learned 0, r = -1, terminal: delta = -1 - 0 = -1, step -0.5:
//            Q(1,0) = -0.5, Q(0,0) = -0.5 + -0.5 * 0.25 = -0.625.
// Episode 2: s0: Q = (-0.625, 0), takes a1: learned 1, r = 0; s1 = (-0.5, 0), greedy a1, max 0: delta = 0.
//            s1 takes a1: learned 2, r = -1, terminal: delta = -1, step -0.5: Q(1,1) = -0.5,
//            Q(0,1) = 0 + -0.5 * 0.25 = -0.125.
// Episode 3: s0: (-0.625, -0.125), takes a1: learned 1, r = 0; s1 = (-0.5, -0.5), tie: greedy a0, max -0.5:
//            delta = 0 + 0.5 * -0.5 - (-0.125) = -0.125, step -0.0625: Q(0,1) = -0.1875.
//            s1 takes a0: learned 1, r = 0, terminal: delta = 0 - (-0.5) = 0.5, step 0.25: Q(1,0) = -0.25,
//            Q(0,1) = -0.1875 + 0.25 * 0.25 = -0.125.
// Final: Q = [[-0.625, -0.125], [-0.25, -0.5]]; greedy (a1, a0) reaches 1, 1: error 0.
TEST(Ql, HandComputedTwoStateToy) {
    for (auto& backend : both_backends()) {
        SCOPED_TRACE(backend->name());
        const Result result = pe::ql::run(*backend, two_state_toy(), toy_config());
        ASSERT_EQ(result.max_actions, 2u);
        EXPECT_EQ(result.q_tables, (std::vector<float>{-0.625f, -0.125f, -0.25f, -0.5f}));
        EXPECT_EQ(result.greedy_actions, (std::vector<std::uint32_t>{1, 0}));
        EXPECT_EQ(result.final_error(0), 0.0f);
        EXPECT_EQ(result.q_updates, 6u);
    }
}

// Watkins Q(lambda) with a full eligibility table, written as the textbook states it (Sutton & Barto, Fig. 7.14),
// drawing the same random decisions as the kernel: E(s,a) += 1; Q += alpha*delta*E for every pair; then
// E *= gamma*lambda if the next action is greedy, else E = 0. `cut_traces` false gives naive Q(lambda).
// Config::trace_cut drops every E below it.
std::vector<float> full_table_watkins(const pe::motion::Reference& reference, const Config& config,
                                      std::uint32_t transform, bool cut_traces) {
    const std::vector<float> values = pe::ql::action_values_for(reference, config)[transform];
    const std::uint32_t frames = reference.frames, actions = std::uint32_t(values.size());
    std::vector<float> q(frames * actions, 0.0f), e(frames * actions);
    const auto greedy = [&](std::uint32_t s) {
        std::uint32_t best = 0;
        for (std::uint32_t a = 1; a < actions; ++a) best = q[s * actions + a] > q[s * actions + best] ? a : best;
        return best;
    };
    const glm::uvec2 key(std::uint32_t(config.seed), std::uint32_t(config.seed >> 32));
    const auto choose = [&](std::uint32_t episode, std::uint32_t frame, float epsilon) {
        const glm::uvec4 block = pe::kernel::ql_random_block(key, episode, frame, 0, transform, frames);
        return pe::kernel::ql_epsilon_greedy(greedy(frame), pe::kernel::ql_decision_words(block, frame), epsilon, actions);
    };
    for (std::uint32_t i = 0; i < config.iterations; ++i) {
        const float epsilon = pe::kernel::ql_epsilon(i, config.iterations, config.epsilon_first, config.epsilon_last);
        for (std::uint32_t step = 0; step < config.steps; ++step) {
            const std::uint32_t episode = i * config.steps + step;
            std::fill(e.begin(), e.end(), 0.0f);
            float learned = reference.start[transform];
            std::uint32_t a = choose(episode, 0, epsilon);
            for (std::uint32_t s = 0; s < frames; ++s) {
                learned += values[a];
                float target = -std::abs(learned - reference.value(s, transform));
                std::uint32_t next_a = 0;
                bool greedy_next = true;
                if (s + 1 < frames) {
                    const std::uint32_t best = greedy(s + 1);
                    next_a = choose(episode, s + 1, epsilon);
                    greedy_next = q[(s + 1) * actions + next_a] == q[(s + 1) * actions + best];
                    target += config.gamma * q[(s + 1) * actions + best];
                }
                const float step_size = config.alpha * (target - q[s * actions + a]);
                e[s * actions + a] += 1.0f;
                for (std::size_t k = 0; k < q.size(); ++k) {
                    q[k] += step_size * e[k];
                    e[k] = greedy_next || !cut_traces ? e[k] * (config.gamma * config.lambda) : 0.0f;
                    if (e[k] < config.trace_cut) e[k] = 0.0f;
                }
                a = next_a;
            }
        }
    }
    return q;
}

std::vector<float> kernel_table(const Result& result, std::uint32_t character, std::uint32_t transform) {
    std::vector<float> table;
    const std::size_t first = (std::size_t(character) * result.transforms + transform) * result.frames * result.max_actions;
    const std::size_t actions = result.action_values[transform].size();
    for (std::uint32_t s = 0; s < result.frames; ++s) {
        const auto row = result.q_tables.begin() + first + std::size_t(s) * result.max_actions;
        table.insert(table.end(), row, row + actions);
    }
    return table;
}

// Exploration at 0.5 makes many non-greedy actions; the kernel's trace list (cut back to the exploratory frame)
// must equal the full table exactly, and differ from never cutting.
TEST(Ql, TracesAreCutAfterExploratoryActions) {
    const pe::motion::Reference walk = pe::ql::synthetic_walk(25);
    Config config;
    config.iterations = 2;
    config.steps = 5;
    config.epsilon_first = 0.5f;
    config.epsilon_last = 0.5f;
    config.keep_q_tables = true;
    auto cpu = pe::make_cpu_backend(0);
    const Result result = pe::ql::run(*cpu, walk, config);
    for (std::uint32_t t : {0u, 2u}) {
        SCOPED_TRACE(t);
        EXPECT_EQ(kernel_table(result, 0, t), full_table_watkins(walk, config, t, true));
        EXPECT_NE(kernel_table(result, 0, t), full_table_watkins(walk, config, t, false));
    }
}

// Without exploration the traces reach back to frame 0 (F^2/2 steps an episode); a cut of 0.05 at
// gamma*lambda = 0.81 stops them after 15 frames. The kernel must equal the full table with the same cut, on
// both backends, and differ from the uncut run.
TEST(Ql, TraceCutEqualsTheFullTableWithTheCut) {
    const pe::motion::Reference walk = pe::ql::synthetic_walk(25);
    Config config;
    config.iterations = 2;
    config.steps = 5;
    config.epsilon_first = 0.0f;
    config.keep_q_tables = true;
    config.trace_cut = 0.05f;
    for (auto& backend : both_backends()) {
        SCOPED_TRACE(backend->name());
        const Result result = pe::ql::run(*backend, walk, config);
        for (std::uint32_t t : {0u, 2u}) {
            SCOPED_TRACE(t);
            const std::vector<float> cut = full_table_watkins(walk, config, t, true);
            EXPECT_EQ(kernel_table(result, 0, t), cut);
            Config uncut = config;
            uncut.trace_cut = 0.0f;
            EXPECT_NE(full_table_watkins(walk, uncut, t, true), cut);
        }
    }
}

// The walk's length: the first k with (gamma*lambda)^k below the cut; every frame without a cut.
TEST(Ql, TraceReachIsTheFirstPowerBelowTheCut) {
    EXPECT_EQ(pe::kernel::ql_trace_reach(0.81f, 0.05f, 25), 15u);    // 0.81^14 = 0.052, 0.81^15 = 0.042
    EXPECT_EQ(pe::kernel::ql_trace_reach(0.81f, 1e-4f, 2000), 44u);  // 0.81^43 = 1.15e-4, 0.81^44 = 9.3e-5
    EXPECT_EQ(pe::kernel::ql_trace_reach(0.81f, 0.0f, 2000), 2000u);
    EXPECT_EQ(pe::kernel::ql_trace_reach(0.81f, 1.0f, 25), 1u);      // only the frame just updated
    EXPECT_EQ(pe::kernel::ql_trace_reach(0.0f, 0.01f, 25), 1u);      // lambda 0: one-step Q-learning
}

// --trace-cut 0 (the default) is the kernel as it was before the cut existed: the FNV-1a 64 hash of every Q
// value (as q_tables.csv lists them) that popengine at commit 335880a wrote for
// `popengine ql --backend cpu --synthetic --characters 5 --iterations 4 --steps 7 --epsilon-first 0.3 --q-tables`.
TEST(Ql, NoTraceCutReproducesTheEarlierKernel) {
    Config config;
    config.characters = 5;
    config.iterations = 4;
    config.steps = 7;
    config.epsilon_first = 0.3f;
    config.keep_q_tables = true;
    for (auto& backend : both_backends()) {
        SCOPED_TRACE(backend->name());
        const Result result = pe::ql::run(*backend, pe::ql::synthetic_walk(25), config);
        std::uint64_t hash = 14695981039346656037ull;
        for (std::uint32_t c = 0; c < result.characters; ++c)
            for (std::uint32_t t = 0; t < result.transforms; ++t)
                for (float q : kernel_table(result, c, t))
                    for (int byte = 0; byte < 4; ++byte) {
                        hash ^= (std::bit_cast<std::uint32_t>(q) >> (8 * byte)) & 0xffu;
                        hash *= 1099511628211ull;
                    }
        EXPECT_EQ(hash, 0xa678fbc8c616d709ull);
    }
}

// lavapipe never fuses multiply-add, the C++ is built with -ffp-contract=off and both run the same float
// operations in the same order, so Q tables, policies and errors agree bit for bit; another device by the one
// rule (tests/test_support.hpp), which reports a whole run's difference. B = 21 leaves a partial workgroup; 50
// steps split an iteration into two dispatches.
TEST(Ql, CpuEqualsVulkan) {
    const pe::motion::Reference walk = pe::ql::synthetic_walk(25);
    for (std::uint32_t steps : {20u, 50u}) {
        SCOPED_TRACE(steps);
        Config config;
        config.characters = 21;
        config.iterations = 3;
        config.steps = steps;
        config.epsilon_first = 0.3f;
        config.epsilon_last = 0.05f;
        config.seed = 0x123456789abcull;
        config.keep_q_tables = true;
        std::vector<Result> results;
        auto backends = both_backends();
        for (auto& backend : backends) results.push_back(pe::ql::run(*backend, walk, config));
        const std::string run = "B21 " + std::to_string(steps) + " steps";
        pe::test::expect_backends_agree(*backends[1], "ql run Q values", run, results[0].q_tables,
                                        results[1].q_tables, pe::test::kWholeRun);
        pe::test::expect_backends_agree(*backends[1], "ql run errors", run, results[0].character_errors,
                                        results[1].character_errors, pe::test::kWholeRun);
        if (pe::test::agrees_bit_for_bit(*backends[1])) {
            EXPECT_EQ(results[0].greedy_actions, results[1].greedy_actions);
            EXPECT_EQ(results[0].best_character, results[1].best_character);
        }
    }
}

TEST(Ql, ErrorFallsOverTwentyIterations) {
    Config config;
    config.characters = 8;
    auto cpu = pe::make_cpu_backend(0);
    const Result result = pe::ql::run(*cpu, pe::ql::synthetic_walk(25), config);
    ASSERT_EQ(result.error_mean.size(), 20u);
    EXPECT_LT(result.error_mean[19], result.error_mean[0]);
    EXPECT_LT(result.error_mean[19], 0.5 * result.error_mean[0]);
    EXPECT_LE(result.error_min[19], result.error_mean[19]);
    EXPECT_GE(result.error_max[19], result.error_mean[19]);
    // The greedy motion is the running sum of the chosen increments from the start pose.
    const pe::motion::Reference motion = result.motion(pe::ql::synthetic_walk(25), result.best_character);
    double error = 0;
    for (std::size_t k = 0; k < motion.values.size(); ++k) {
        error += std::abs(motion.values[k] - pe::ql::synthetic_walk(25).values[k]);
    }
    EXPECT_NEAR(error / motion.values.size(), result.final_error(result.best_character), 1e-4);
}

TEST(Ql, SameSeedSameResultOtherSeedOtherPolicies) {
    Config config;
    config.characters = 3;
    config.iterations = 2;
    config.steps = 10;
    config.epsilon_first = 0.5f;
    auto cpu = pe::make_cpu_backend(0);
    const pe::motion::Reference walk = pe::ql::synthetic_walk(25);
    const Result first = pe::ql::run(*cpu, walk, config);
    EXPECT_EQ(first.greedy_actions, pe::ql::run(*cpu, walk, config).greedy_actions);
    config.seed = 2;
    EXPECT_NE(first.greedy_actions, pe::ql::run(*cpu, walk, config).greedy_actions);
}

TEST(Ql, DefaultActionsSpanTheIncrementsAndIncludeZero) {
    const pe::motion::Reference walk = pe::ql::synthetic_walk(25);
    const auto values = pe::ql::action_values_for(walk, Config{});
    ASSERT_EQ(values.size(), 6u);
    for (std::uint32_t t = 0; t < 6; ++t) {
        SCOPED_TRACE(t);
        float largest = 0;
        for (std::uint32_t f = 0; f < walk.frames; ++f) largest = std::max(largest, std::abs(walk.increment(f, t)));
        ASSERT_EQ(values[t].size(), t < 2 ? 11u : 40u);
        EXPECT_EQ(values[t][values[t].size() / 2], 0.0f);
        EXPECT_FLOAT_EQ(values[t].front(), t < 2 ? -largest : -largest * 20.0f / 19.0f);
        EXPECT_FLOAT_EQ(values[t].back(), largest);
    }
}

TEST(Ql, BadInputIsRefusedBeforeAnyWork) {
    const pe::motion::Reference walk = pe::ql::synthetic_walk(25);
    const auto refused = [&](auto change) {
        Config config;
        change(config);
        return config;
    };
    const std::vector<Config> bad = {
        refused([](Config& c) { c.translation_actions = 1; }),
        refused([](Config& c) { c.rotation_actions = 0; }),
        refused([](Config& c) { c.action_values = {{0.0f}, {0.0f, 1.0f}, {0.0f, 1.0f}, {0.0f, 1.0f}, {0.0f, 1.0f}, {0.0f, 1.0f}}; }),
        refused([](Config& c) { c.action_values = {{0.0f, 1.0f}}; }),   // one set for six channels
        refused([](Config& c) { c.alpha = 0.0f; }),
        refused([](Config& c) { c.alpha = 1.5f; }),
        refused([](Config& c) { c.gamma = 1.0f; }),
        refused([](Config& c) { c.gamma = -0.1f; }),
        refused([](Config& c) { c.lambda = 1.01f; }),
        refused([](Config& c) { c.lambda = std::nanf(""); }),
        refused([](Config& c) { c.epsilon_first = 2.0f; }),
        refused([](Config& c) { c.characters = 0; }),
        refused([](Config& c) { c.iterations = 0; }),
        refused([](Config& c) { c.steps = 0; }),
    };
    for (auto& backend : both_backends()) {
        SCOPED_TRACE(backend->name());
        for (const Config& config : bad) EXPECT_THROW(pe::ql::run(*backend, walk, config), pe::InputError);
        pe::motion::Reference broken = walk;
        broken.start.pop_back();
        EXPECT_THROW(pe::ql::run(*backend, broken, Config{}), pe::InputError);
        Config too_many;
        too_many.characters = 4'000'000'000u;   // the results alone exceed host memory
        EXPECT_THROW(pe::ql::run(*backend, walk, too_many), pe::ResourceError);
    }
    auto vulkan = pe::make_vulkan_backend(std::nullopt);
    Config over_device;   // 24 KB of Q tables per character
    over_device.characters = std::uint32_t(vulkan->limits().memory_bytes / 24000 + 1);
    EXPECT_THROW(pe::ql::run(*vulkan, walk, over_device), pe::ResourceError);
    Config long_frame;   // longer episodes are split over dispatches, but one frame's greedy scan is not
    long_frame.rotation_actions = 70000;
    EXPECT_THROW(pe::ql::run(*vulkan, walk, long_frame), pe::ResourceError);
}

}  // namespace

namespace {

int run_cli(const std::string& arguments) {
    const int status = std::system((std::string(POPENGINE_CLI) + " ql " + arguments + " >/dev/null 2>&1").c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(QlCli, WritesErrorCurvesAndGreedyMotion) {
    const std::filesystem::path out = std::filesystem::temp_directory_path() / ("popengine_ql_cli_" + std::to_string(getpid()));
    ASSERT_EQ(run_cli("--backend cpu --characters 3 --iterations 4 --steps 5 --out " + out.string()), 0);
    std::ifstream errors(out / "errors.csv");
    std::string line;
    std::vector<std::string> lines;
    while (std::getline(errors, line)) lines.push_back(line);
    ASSERT_EQ(lines.size(), 5u);
    EXPECT_EQ(lines[0], "iteration,mean,min,max");
    EXPECT_EQ(lines[4].rfind("4,", 0), 0u);
    const pe::motion::Reference motion = pe::motion::read_reference_csv_file((out / "greedy_motion.csv").string());
    EXPECT_EQ(motion.frames, 25u);
    EXPECT_EQ(motion.transforms(), 6u);
    std::filesystem::remove_all(out);
    EXPECT_EQ(run_cli("--backend cpu --lambda 2"), 2);
    EXPECT_EQ(run_cli("--backend cpu --steps 0"), 2);
}

// With progress shown (as the CLI does) a Vulkan run is one submit per iteration, the zeroing of its tables in
// the first: the device-lost seam lets exactly the first N submissions finish.
TEST(QlCli, AVulkanRunIsOneSubmitPerIterationShown) {
    const auto run_with_submits = [](int submits) {
        const std::string command = "POPENGINE_INJECT_DEVICE_LOST_AFTER=" + std::to_string(submits) + " " +
                                    POPENGINE_CLI + " ql --backend vulkan --characters 3 --iterations 4 --steps 3 " +
                                    ">/dev/null 2>&1";
        const int status = std::system(command.c_str());
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    };
    EXPECT_EQ(run_with_submits(4), 0);
    EXPECT_EQ(run_with_submits(3), 4);   // VK_ERROR_DEVICE_LOST
}

}  // namespace
