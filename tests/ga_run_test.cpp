// The GA engine end to end: determinism, CPU == Vulkan across every pairing x mating, elitism, convergence,
// refusal of impossible configurations, and ga::Engine driven step by step.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "errors.hpp"
#include "ga/engine.hpp"
#include "ga/ga.hpp"
#include "test_support.hpp"

namespace {

using pe::ga::Config;
using pe::ga::Layout;
using pe::ga::Mating;
using pe::ga::Pairing;

std::vector<pe::ga::Setting> every_setting() {
    std::vector<pe::ga::Setting> settings;
    for (Pairing pairing : {Pairing::top_bottom, Pairing::random, Pairing::rank_weighted, Pairing::cost_weighted,
                            Pairing::tournament})
        for (Mating mating : {Mating::two_point, Mating::uniform, Mating::blend}) settings.push_back({pairing, mating});
    return settings;
}

Config small_config(Layout layout) {
    Config config;
    config.population = 24;
    config.settings = every_setting();
    config.trials = 2;
    config.max_generations = 6;
    config.acceptable_cost = 0.0;   // run every generation
    config.layout = layout;
    config.seed = 2024;
    return config;
}

// The backends agree by the one rule (tests/test_support.hpp): bit for bit on lavapipe.
TEST(GaRun, CpuAndVulkanAgreeForEveryPairingAndMating) {
    const pe::motion::Reference reference = pe::test::walk_reference(5, 6);
    for (Layout layout : {Layout::clustered, Layout::whole_motion}) {
        SCOPED_TRACE(pe::ga::to_string(layout));
        auto cpu = pe::make_cpu_backend(0);
        auto vulkan = pe::make_vulkan_backend(std::nullopt);
        pe::test::expect_ga_runs_agree(*vulkan, "every setting, " + pe::ga::to_string(layout),
                                       pe::ga::run(*cpu, reference, small_config(layout)),
                                       pe::ga::run(*vulkan, reference, small_config(layout)));
    }
}

TEST(GaRun, TheSameSeedGivesTheSameRunAndAnotherSeedAnother) {
    const pe::motion::Reference reference = pe::test::walk_reference(5, 6);
    auto cpu = pe::make_cpu_backend(0);
    Config config = small_config(Layout::clustered);
    const pe::ga::Result first = pe::ga::run(*cpu, reference, config);
    const pe::ga::Result again = pe::ga::run(*cpu, reference, config);
    for (std::size_t p = 0; p < first.populations.size(); ++p) {
        EXPECT_EQ(first.populations[p].best_cost_curve, again.populations[p].best_cost_curve);
    }
    config.seed = 2025;
    const pe::ga::Result other = pe::ga::run(*cpu, reference, config);
    EXPECT_NE(first.populations[0].best_cost_curve, other.populations[0].best_cost_curve);
}

TEST(GaRun, TheBestCostNeverIncreases) {
    const pe::motion::Reference reference = pe::test::walk_reference(5, 6);
    auto cpu = pe::make_cpu_backend(0);
    const pe::ga::Result result = pe::ga::run(*cpu, reference, small_config(Layout::whole_motion));
    for (const auto& population : result.populations) {
        for (std::size_t g = 1; g < population.best_cost_curve.size(); ++g) {
            EXPECT_LE(population.best_cost_curve[g], population.best_cost_curve[g - 1]);
        }
    }
}

TEST(GaRun, ConvergesOnASyntheticWalk) {
    const pe::motion::Reference reference = pe::test::walk_reference(25, 6);
    auto vulkan = pe::make_vulkan_backend(std::nullopt);
    Config config;
    config.population = 320;
    config.settings = {{Pairing::random, Mating::blend}};
    config.max_generations = 100;
    config.acceptable_cost = 0.1;
    const pe::ga::Result result = pe::ga::run(*vulkan, reference, config);
    const pe::ga::TrialResult& trial = result.trials[0];
    for (const auto& cluster : result.populations) EXPECT_LT(cluster.best_cost, 0.1f);   // every cluster reached AC
    // Genes start within each channel's own range, so the initial best is already close: a fifth of it remains.
    EXPECT_LT(trial.cost, trial.cost_curve.front() / 5);
    EXPECT_LT(trial.steps, 100u);
    EXPECT_LT(trial.motion_error, 0.1f * 25);            // chained over 25 frames, errors add up at worst
}

TEST(GaRun, StoppedPopulationsAreNotBredFurther) {
    const pe::motion::Reference reference = pe::test::walk_reference(5, 6);
    auto cpu = pe::make_cpu_backend(0);
    Config config = small_config(Layout::clustered);
    config.acceptable_cost = 1e9;   // every initial population is already good enough
    const pe::ga::Result result = pe::ga::run(*cpu, reference, config);
    for (const auto& population : result.populations) EXPECT_EQ(population.generations, 0u);
    EXPECT_EQ(result.bytes_to_backend, 0u);
}

TEST(GaRun, RefusesImpossibleConfigurations) {
    const pe::motion::Reference reference = pe::test::walk_reference(5, 6);
    auto cpu = pe::make_cpu_backend(1);
    auto refused = [&](auto change) {
        Config config = small_config(Layout::clustered);
        change(config);
        EXPECT_THROW(pe::ga::run(*cpu, reference, config), pe::InputError);
    };
    refused([](Config& c) { c.population = 3; });
    refused([](Config& c) { c.keep_fraction = 0.05; });    // keeps 1 of 24
    refused([](Config& c) { c.keep_fraction = 1.0; });
    refused([](Config& c) { c.mutation_rate = 1.5; });
    refused([](Config& c) { c.mutation_rate = -0.1; });
    refused([](Config& c) { c.blend_rate = 2.0f; });
    refused([](Config& c) { c.acceptable_cost = -1.0; });
    refused([](Config& c) { c.max_generations = 0; });
    refused([](Config& c) { c.tournament_size = 13; });     // more than the 12 survivors
    refused([](Config& c) { c.settings.clear(); });
    pe::motion::Reference still = reference;
    for (float& v : still.values) v = 0.0f;
    for (float& v : still.start) v = 0.0f;
    EXPECT_THROW(pe::ga::run(*cpu, still, small_config(Layout::clustered)), pe::InputError);
    Config huge = small_config(Layout::whole_motion);
    huge.population = 200000000;                            // 15 settings x 2 trials x 2e8 x 30 genes: terabytes
    EXPECT_THROW(pe::ga::run(*cpu, reference, huge), pe::ResourceError);
}

using pe::test::both_backends;

void expect_identical_populations(const pe::ga::Result& a, const pe::ga::Result& b) {
    ASSERT_EQ(a.populations.size(), b.populations.size());
    for (std::size_t p = 0; p < a.populations.size(); ++p) {
        EXPECT_EQ(a.populations[p].generations, b.populations[p].generations) << "population " << p;
        EXPECT_EQ(a.populations[p].best_cost_curve, b.populations[p].best_cost_curve) << "population " << p;
    }
}

// Driven by hand, the engine breeds one generation a step: every population's curve grows by one value that
// never exceeds the last (the best chromosome is never replaced), and it is done after MI steps.
TEST(GaEngine, StepsOneGenerationAtATime) {
    const pe::motion::Reference reference = pe::test::walk_reference(5, 6);
    auto cpu = pe::make_cpu_backend(0);
    const Config config = small_config(Layout::clustered);
    pe::ga::Engine engine(*cpu, reference, config);
    const std::size_t populations = config.settings.size() * config.trials * reference.frames;
    EXPECT_EQ(engine.generation(), 0u);
    EXPECT_EQ(engine.running(), populations);
    pe::ga::Result before = engine.result();
    for (std::uint32_t g = 1; g <= config.max_generations; ++g) {
        ASSERT_FALSE(engine.done());
        engine.step();
        EXPECT_EQ(engine.generation(), g);
        const pe::ga::Result after = engine.result();
        for (std::size_t p = 0; p < populations; ++p) {
            const std::vector<float>& curve = after.populations[p].best_cost_curve;
            ASSERT_EQ(curve.size(), g + 1u) << "population " << p;
            EXPECT_EQ(after.populations[p].generations, g);
            EXPECT_LE(curve.back(), before.populations[p].best_cost_curve.back()) << "population " << p;
        }
        before = after;
    }
    EXPECT_TRUE(engine.done());
}

// A checkpoint written between steps and resumed by a new engine ends where the uninterrupted engine ends.
TEST(GaEngine, ResumesFromACheckpointWrittenBetweenSteps) {
    const pe::motion::Reference reference = pe::test::walk_reference(5, 6);
    for (auto& backend : both_backends()) {
        const pe::test::TemporaryFolder folder("ga_engine_" + backend->name());
        const std::string path = (folder.path() / "run.ckpt").string();
        Config config = small_config(Layout::whole_motion);
        config.islands.islands = 2;
        config.islands.period = 2;
        pe::ga::Engine whole(*backend, reference, config);
        while (!whole.done()) {
            whole.step();
            if (whole.generation() == 3) whole.checkpoint(path);
        }
        config.resume_from = path;
        pe::ga::Engine resumed(*backend, reference, config);
        EXPECT_EQ(resumed.generation(), 3u);
        while (!resumed.done()) resumed.step();
        expect_identical_populations(whole.result(), resumed.result());
    }
}

// Engine::population: a population's genes and costs slot by slot, each cost the sphere's sum of squares of its
// genes (the formula in double: the kernel sums in float), the best of them the population's best cost.
TEST(GaEngine, APopulationsChromosomesCostWhatItsCostsSay) {
    auto cpu = pe::make_cpu_backend(0);
    Config config = small_config(Layout::whole_motion);
    config.settings.resize(2);
    const pe::ga::Problem sphere = pe::ga::benchmark_problem("sphere", 5);
    pe::ga::Engine engine(*cpu, sphere, config);
    while (!engine.done()) engine.step();
    ASSERT_EQ(engine.populations(), 4u);   // settings x trials
    const pe::ga::Result result = engine.result();
    for (std::uint32_t p = 0; p < engine.populations(); ++p) {
        const pe::ga::Engine::Chromosomes chromosomes = engine.population(p);
        ASSERT_EQ(chromosomes.genes.size(), std::size_t(config.population) * sphere.genes);
        ASSERT_EQ(chromosomes.costs.size(), config.population);
        for (std::uint32_t c = 0; c < config.population; ++c) {
            double sum = 0;
            for (std::uint32_t g = 0; g < sphere.genes; ++g) sum += std::pow(double(chromosomes.genes[c * sphere.genes + g]), 2);
            EXPECT_NEAR(chromosomes.costs[c], sum, 1e-5 * sum + 1e-6) << "population " << p << " chromosome " << c;
        }
        EXPECT_EQ(*std::min_element(chromosomes.costs.begin(), chromosomes.costs.end()), result.populations[p].best_cost);
    }
    EXPECT_THROW(engine.population(4), pe::InputError);
}

}  // namespace
