// A problem costed on the host (ga::host_cost_problem): the engine's costs are the host cost's of the genes the
// backend holds, recomputed here by hand; the GA reaches its optimum and the backends agree; its failures and the
// oversampling it cannot take are refused.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "backend.hpp"
#include "errors.hpp"
#include "ga/engine.hpp"
#include "ga/problem.hpp"
#include "test_support.hpp"

namespace {

constexpr std::uint32_t kGenes = 5;
constexpr float kShift = 1.25f;

// sum |x_i - kShift|, minimum 0 at x = kShift: a cost no kernel computes.
pe::ga::Problem shifted_l1(std::uint64_t* calls = nullptr) {
    return pe::ga::host_cost_problem("shifted l1", kGenes, 4.0f,
        [calls](std::vector<float> genes, std::uint32_t g, std::span<float> costs) {
            if (calls) ++*calls;
            for (std::size_t i = 0; i < costs.size(); ++i) {
                float sum = 0;
                for (std::uint32_t k = 0; k < g; ++k) sum += std::fabs(genes[i * g + k] - kShift);
                costs[i] = sum;
            }
        });
}

pe::ga::Config small_config() {
    pe::ga::Config config;
    config.population = 64;
    config.oversample = 1;
    config.max_generations = 150;
    config.acceptable_cost = 0;
    config.trials = 2;
    return config;
}

// The cost of chromosome c as computed by hand, in double, from the genes the backend holds.
double hand_cost(const std::vector<float>& genes, std::uint32_t c) {
    double sum = 0;
    for (std::uint32_t k = 0; k < kGenes; ++k) sum += std::fabs(double(genes[c * kGenes + k]) - kShift);
    return sum;
}

TEST(HostCost, TheEngineRanksByTheHostCostAndTheBackendsAgree) {
    std::vector<pe::ga::Result> results;
    auto backends = pe::test::both_backends();
    for (auto& backend : backends) {
        std::uint64_t calls = 0;
        pe::ga::Engine engine(*backend, shifted_l1(&calls), small_config());
        while (!engine.done()) engine.step();
        EXPECT_EQ(calls, 1 + small_config().max_generations) << "one call for the initial population, one a generation";
        for (std::uint32_t p = 0; p < engine.populations(); ++p) {
            const pe::ga::Engine::Chromosomes chromosomes = engine.population(p);
            for (std::uint32_t c = 0; c < chromosomes.costs.size(); ++c)
                EXPECT_NEAR(chromosomes.costs[c], hand_cost(chromosomes.genes, c), 1e-5) << backend->name() << " " << p;
        }
        results.push_back(engine.result());
        for (const pe::ga::TrialResult& trial : results.back().trials) {
            EXPECT_LT(trial.cost, 0.05) << backend->name();
            for (float gene : trial.best_genes) EXPECT_NEAR(gene, kShift, 0.05) << backend->name();
        }
    }
    pe::test::expect_ga_runs_agree(*backends[1], "host cost", results[0], results[1]);
}

TEST(HostCost, OversamplingIsRefusedByTheProblemsName) {
    auto cpu = pe::make_cpu_backend(1);
    pe::ga::Config config = small_config();
    config.oversample = 2;
    try {
        pe::ga::Engine engine(*cpu, shifted_l1(), config);
        FAIL() << "oversample 2 accepted";
    } catch (const pe::InputError& error) {
        EXPECT_NE(std::string(error.what()).find("'shifted l1'"), std::string::npos) << error.what();
        EXPECT_NE(std::string(error.what()).find("oversample"), std::string::npos) << error.what();
    }
    EXPECT_THROW(pe::ga::host_cost_problem("none", kGenes, 1.0f, {}), pe::InputError);
    EXPECT_THROW(pe::ga::host_cost_problem("", kGenes, 1.0f, shifted_l1().host_cost).validate(), pe::InputError);
}

// A cost that throws, or gives NaN, at generation 3: the error leaves step(), and the engine takes no more steps
// or checkpoints, since its genes and costs no longer agree.
TEST(HostCost, AFailedCostLeavesTheEngineRefusingSteps) {
    auto cpu = pe::make_cpu_backend(1);
    for (const bool nan : {false, true}) {
        std::uint64_t calls = 0;
        pe::ga::Problem problem = shifted_l1();
        const pe::ga::Problem::HostCost good = problem.host_cost;
        problem.host_cost = [&](std::vector<float> genes, std::uint32_t g, std::span<float> costs) {
            good(std::move(genes), g, costs);
            if (++calls < 4) return;
            if (!nan) throw std::runtime_error("the user's cost failed");
            costs[1] = NAN;
        };
        pe::ga::Engine engine(*cpu, problem, small_config());
        engine.step();
        engine.step();
        if (nan) {
            EXPECT_THROW(engine.step(), pe::InputError);
        } else {
            EXPECT_THROW(engine.step(), std::runtime_error);
        }
        try {
            engine.step();
            FAIL() << "a step after the failure was taken";
        } catch (const pe::InputError& error) {
            EXPECT_NE(std::string(error.what()).find("refuses to step"), std::string::npos) << error.what();
        }
        EXPECT_THROW(engine.checkpoint(testing::TempDir() + "host_cost.ckpt"), pe::InputError);
    }
}

}  // namespace
