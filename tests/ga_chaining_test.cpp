// The GA's learned chaining (issue 14 point 5): each cluster is costed from the pose its run's best chromosomes
// reach through the cluster before it. Checked against costs recomputed here from the reported best chromosomes,
// between the backends bit for bit, across a checkpoint, and by the drift it removes on the bundled walk.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "errors.hpp"
#include "backend.hpp"
#include "ga/checkpoint.hpp"
#include "ga/engine.hpp"
#include "ga/ga.hpp"
#include "motion/bundled.hpp"
#include "test_support.hpp"

namespace {

using pe::ga::Chaining;
using pe::ga::Config;

Config chained_config(Chaining chaining) {
    Config config;
    config.population = 24;
    config.settings = {{pe::ga::Pairing::random, pe::ga::Mating::blend}, {pe::ga::Pairing::tournament, pe::ga::Mating::two_point}};
    config.trials = 2;
    config.max_generations = 8;
    config.acceptable_cost = 0.0;
    config.chaining = chaining;
    config.seed = 77;
    return config;
}

// Cluster f's cost recomputed from the trial's best chromosomes, in double: mean_t |base_f + x_f - original_f|,
// base_f = start + the best increments of clusters 0 .. f - 1 (learned) or the original pose of frame f - 1.
std::vector<double> oracle_cluster_costs(const pe::motion::Reference& reference, const pe::ga::TrialResult& trial,
                                         Chaining chaining) {
    const std::uint32_t t_count = reference.transforms();
    std::vector<double> pose(reference.start.begin(), reference.start.end());
    std::vector<double> costs;
    for (std::uint32_t f = 0; f < reference.frames; ++f) {
        if (chaining == Chaining::original && f > 0)
            for (std::uint32_t t = 0; t < t_count; ++t) pose[t] = reference.value(f - 1, t);
        double sum = 0;
        for (std::uint32_t t = 0; t < t_count; ++t) {
            pose[t] += trial.best_genes[std::size_t(f) * t_count + t];
            sum += std::abs(pose[t] - reference.value(f, t));
        }
        costs.push_back(sum / t_count);
    }
    return costs;
}

// The pose each run's chromosomes reach cluster after cluster, summed in float from the start pose: the base of
// cluster f is the start plus the increments of clusters 0 .. f - 1 of `chosen` (one chromosome per population,
// [population][gene]); [run x F + f][transform].
std::vector<float> chained_bases(const pe::motion::Reference& reference, const std::vector<float>& chosen) {
    const std::uint32_t t_count = reference.transforms();
    const std::size_t runs = chosen.size() / (std::size_t(reference.frames) * t_count);
    std::vector<float> bases;
    for (std::size_t run = 0; run < runs; ++run) {
        std::vector<float> pose = reference.start;
        for (std::uint32_t f = 0; f < reference.frames; ++f) {
            bases.insert(bases.end(), pose.begin(), pose.end());
            for (std::uint32_t t = 0; t < t_count; ++t) pose[t] += chosen[(run * reference.frames + f) * t_count + t];
        }
    }
    return bases;
}

// Every population's lowest-cost chromosome (ties: the lower slot), [population][gene].
std::vector<float> lowest_cost_chromosomes(const std::vector<float>& genes, const std::vector<float>& costs,
                                           const pe::BatchShape& shape) {
    std::vector<float> chosen;
    for (std::uint32_t p = 0; p < shape.populations; ++p) {
        const auto first = costs.begin() + std::ptrdiff_t(p) * shape.chromosomes;
        const auto c = std::size_t(std::min_element(first, first + shape.chromosomes) - costs.begin());
        chosen.insert(chosen.end(), genes.begin() + std::ptrdiff_t(c * shape.genes),
                      genes.begin() + std::ptrdiff_t((c + 1) * shape.genes));
    }
    return chosen;
}

// The costs of a checkpoint's genes measured from other bases, on a batch of a backend of its own.
std::vector<float> costs_from(pe::Backend& backend, const pe::motion::Reference& reference, const Config& config,
                              const pe::ga::Checkpoint& checkpoint, const std::vector<float>& bases) {
    const auto runs = std::uint32_t(config.settings.size() * config.trials);
    pe::Targets targets = pe::ga::targets_for(reference, config.layout, config.cost, runs, 1, Chaining::learned);
    const std::uint32_t t_count = reference.transforms();
    for (std::size_t row = 0; row < bases.size() / t_count; ++row)
        std::copy_n(bases.begin() + std::ptrdiff_t(row * t_count), t_count, targets.rows.begin() + std::ptrdiff_t(row * targets.row_stride()));
    auto batch = backend.create_batch(checkpoint.shape, std::move(targets));
    backend.write_genes(*batch, checkpoint.genes);
    std::vector<float> costs(checkpoint.shape.chromosome_count());
    backend.evaluate(*batch, costs);
    return costs;
}

// Learned chaining after every generation: each base is the pose the run's lowest-cost chromosomes reach, their
// costs measured from those same bases (the fixed point), recomputed here on a batch of another backend from the
// checkpoint's genes; at most clusters + 1 passes (as the backend counts its evaluate calls); and each generation
// costs its children and re-costs the populations whose base moved, each at most once a pass.
TEST(GaChaining, EveryGenerationEndsWithTheBasesAtTheChainedBestPose) {
    const pe::motion::Reference reference = pe::test::walk_reference(6, 4);
    auto cpu = pe::make_cpu_backend(0);
    auto oracle_backend = pe::make_cpu_backend(0);
    const pe::test::TemporaryFolder folder("ga_chaining_passes");
    const Config config = chained_config(Chaining::learned);   // AC 0: every population breeds every generation
    pe::ga::Engine engine(*cpu, reference, config);
    const auto recosts = [&] { return cpu->op_times()[pe::Op::evaluate].calls; };
    const auto checkpoint_now = [&] {
        const std::string path = (folder.path() / ("g" + std::to_string(engine.generation()))).string();
        engine.checkpoint(path);
        return pe::ga::read_checkpoint(path);
    };
    const pe::ga::Checkpoint initial = checkpoint_now();
    // Before the first pass every cluster starts from the original pose of the frame before it.
    const pe::Targets original = pe::ga::targets_for(reference, config.layout, config.cost, 4, 1, Chaining::learned);
    std::vector<float> before;
    for (std::size_t row = 0; row < original.row_count(); ++row)
        before.insert(before.end(), original.rows.begin() + std::ptrdiff_t(row * original.row_stride()),
                      original.rows.begin() + std::ptrdiff_t(row * original.row_stride() + reference.transforms()));
    const pe::BatchShape& shape = initial.shape;
    // Rows (a population each here: one island) whose base differs between two sets of bases.
    const auto moved_rows = [&](const std::vector<float>& from, const std::vector<float>& to) {
        std::uint64_t moved = 0;
        for (std::size_t row = 0; row < shape.populations; ++row) {
            const auto first = std::ptrdiff_t(row * reference.transforms());
            moved += !std::equal(from.begin() + first, from.begin() + first + reference.transforms(), to.begin() + first);
        }
        return moved;
    };
    const std::uint64_t initial_candidates = std::uint64_t(config.oversample + 1) * shape.chromosome_count();
    const std::uint64_t children = std::uint64_t(shape.populations) * config.children();
    const std::uint64_t passes = reference.frames + 1u;
    std::vector<pe::ga::Checkpoint> after_each = {initial};
    std::uint64_t calls = recosts();
    std::uint64_t evaluations = engine.result().evaluations;
    EXPECT_LE(calls, passes);
    EXPECT_GE(evaluations, initial_candidates + moved_rows(before, initial.bases) * shape.chromosomes);
    EXPECT_LE(evaluations, initial_candidates + calls * shape.chromosome_count());
    std::uint64_t moved_at_all = moved_rows(before, initial.bases);
    while (!engine.done()) {
        engine.step();
        after_each.push_back(checkpoint_now());
        const std::uint64_t generation_calls = recosts() - calls;
        const std::uint64_t generation_evaluations = engine.result().evaluations - evaluations;
        const std::uint64_t moved = moved_rows(after_each[after_each.size() - 2].bases, after_each.back().bases);
        EXPECT_LE(generation_calls, passes) << "generation " << engine.generation();
        EXPECT_GE(generation_evaluations, children + moved * shape.chromosomes) << "generation " << engine.generation();
        EXPECT_LE(generation_evaluations, children + generation_calls * shape.chromosome_count())
            << "generation " << engine.generation();
        moved_at_all += moved;
        calls = recosts();
        evaluations = engine.result().evaluations;
    }
    EXPECT_GT(moved_at_all, 0u) << "the bases should follow the learned pose";
    for (const pe::ga::Checkpoint& state : after_each) {
        const std::vector<float> costs = costs_from(*oracle_backend, reference, config, state, state.bases);
        EXPECT_EQ(state.bases, chained_bases(reference, lowest_cost_chromosomes(state.genes, costs, state.shape)))
            << "generation " << state.generation;
    }
}

// Every cluster's reported best cost is its best chromosome's cost from the chained bases, and so the trial's
// cost is its learned motion's error; the original bases give other costs, so the check can fail.
TEST(GaChaining, ClusterCostsAreMeasuredFromTheChainedBestPose) {
    const pe::motion::Reference reference = pe::test::walk_reference(6, 4);
    auto cpu = pe::make_cpu_backend(0);
    const Config config = chained_config(Chaining::learned);
    const pe::ga::Result result = pe::ga::run(*cpu, reference, config);
    double largest_gap_to_original = 0;
    for (std::size_t r = 0; r < result.trials.size(); ++r) {
        const pe::ga::TrialResult& trial = result.trials[r];
        const std::vector<double> learned = oracle_cluster_costs(reference, trial, Chaining::learned);
        const std::vector<double> original = oracle_cluster_costs(reference, trial, Chaining::original);
        for (std::uint32_t f = 0; f < reference.frames; ++f) {
            const float reported = result.populations[r * reference.frames + f].best_cost;   // one island
            EXPECT_NEAR(reported, learned[f], 1e-4 * std::max(1.0, learned[f])) << "trial " << r << " cluster " << f;
            largest_gap_to_original = std::max(largest_gap_to_original, std::abs(reported - original[f]));
        }
        EXPECT_NEAR(trial.cost, trial.motion_error, 1e-4 * std::max(1.0f, trial.motion_error)) << "trial " << r;
    }
    EXPECT_GT(largest_gap_to_original, 1e-2);
}

// The original chaining keeps the fixed bases: the same oracle with the original pose of frame f - 1.
TEST(GaChaining, OriginalChainingCostsFromTheOriginalPreviousFrame) {
    const pe::motion::Reference reference = pe::test::walk_reference(6, 4);
    auto cpu = pe::make_cpu_backend(0);
    const pe::ga::Result result = pe::ga::run(*cpu, reference, chained_config(Chaining::original));
    for (std::size_t r = 0; r < result.trials.size(); ++r) {
        const std::vector<double> original = oracle_cluster_costs(reference, result.trials[r], Chaining::original);
        for (std::uint32_t f = 0; f < reference.frames; ++f)
            EXPECT_NEAR(result.populations[r * reference.frames + f].best_cost, original[f], 1e-4 * std::max(1.0, original[f]));
    }
}

// With AC, a run ends only when every cluster is below AC against the final bases (or at MI): a stopped cluster
// whose base moves is judged again.
TEST(GaChaining, StoppingIsJudgedAgainstTheFinalBases) {
    const pe::motion::Reference reference = pe::test::walk_reference(6, 4);
    auto cpu = pe::make_cpu_backend(0);
    Config config = chained_config(Chaining::learned);
    config.acceptable_cost = 2.0;
    config.max_generations = 60;
    const pe::ga::Result result = pe::ga::run(*cpu, reference, config);
    for (std::size_t r = 0; r < result.trials.size(); ++r) {
        const std::vector<double> costs = oracle_cluster_costs(reference, result.trials[r], Chaining::learned);
        for (std::uint32_t f = 0; f < reference.frames; ++f) {
            const pe::ga::PopulationResult& population = result.populations[r * reference.frames + f];
            EXPECT_TRUE(costs[f] < config.acceptable_cost + 1e-4 || population.generations == config.max_generations)
                << "trial " << r << " cluster " << f << ": cost " << costs[f] << " after " << population.generations;
        }
    }
}

void expect_bitwise_equal(const pe::ga::Result& a, const pe::ga::Result& b) {
    ASSERT_EQ(a.populations.size(), b.populations.size());
    for (std::size_t p = 0; p < a.populations.size(); ++p) {
        EXPECT_EQ(a.populations[p].generations, b.populations[p].generations) << "population " << p;
        EXPECT_EQ(a.populations[p].best_cost_curve, b.populations[p].best_cost_curve) << "population " << p;
    }
    ASSERT_EQ(a.trials.size(), b.trials.size());
    for (std::size_t t = 0; t < a.trials.size(); ++t) {
        EXPECT_EQ(a.trials[t].best_genes, b.trials[t].best_genes) << "trial " << t;
        EXPECT_EQ(a.trials[t].learned.values, b.trials[t].learned.values) << "trial " << t;
    }
    EXPECT_EQ(a.evaluations, b.evaluations);
    EXPECT_EQ(a.bytes_from_backend, b.bytes_from_backend);
}

// lavapipe and the CPU backend (both without fused multiply-adds) agree bit for bit, islands included; another
// device by the one rule (tests/test_support.hpp).
TEST(GaChaining, CpuAndVulkanAgreeBitForBit) {
    const pe::motion::Reference reference = pe::test::walk_reference(6, 4);
    Config config = chained_config(Chaining::learned);
    config.islands.islands = 2;
    config.islands.period = 3;
    config.acceptable_cost = 1.0;   // stops and restarts too
    auto cpu = pe::make_cpu_backend(0);
    auto vulkan = pe::make_vulkan_backend(std::nullopt);
    pe::test::expect_ga_runs_agree(*vulkan, "learned chaining, 2 islands", pe::ga::run(*cpu, reference, config),
                                   pe::ga::run(*vulkan, reference, config));
}

// A resumed engine puts the checkpoint's bases back (the chained pose of its best chromosomes) and ends where the
// uninterrupted one ends. A checkpoint of the other chaining is refused.
TEST(GaChaining, ResumesAndRefusesTheOtherChaining) {
    const pe::motion::Reference reference = pe::test::walk_reference(6, 4);
    auto cpu = pe::make_cpu_backend(0);
    const pe::test::TemporaryFolder folder("ga_chaining");
    const std::string path = (folder.path() / "run.ckpt").string();
    Config config = chained_config(Chaining::learned);
    pe::ga::Engine whole(*cpu, reference, config);
    while (!whole.done()) {
        whole.step();
        if (whole.generation() == 3) whole.checkpoint(path);
    }
    const pe::ga::Checkpoint state = pe::ga::read_checkpoint(path);
    auto oracle_backend = pe::make_cpu_backend(0);
    const std::vector<float> costs = costs_from(*oracle_backend, reference, config, state, state.bases);
    EXPECT_EQ(state.bases, chained_bases(reference, lowest_cost_chromosomes(state.genes, costs, state.shape)));
    config.resume_from = path;
    pe::ga::Engine resumed(*cpu, reference, config);
    while (!resumed.done()) resumed.step();
    expect_bitwise_equal(whole.result(), resumed.result());
    config.chaining = Chaining::original;
    EXPECT_THROW(pe::ga::Engine(*cpu, reference, config), pe::InputError);
}

// Mean |learned - original| of the pelvis height (Hips.Yposition) over the clip, relative to its range.
double hip_height_error(const pe::motion::Reference& reference, const pe::motion::Reference& learned) {
    const auto channel = std::find(reference.channels.begin(), reference.channels.end(), "Hips.Yposition");
    const auto t = std::uint32_t(channel - reference.channels.begin());
    double low = 1e30, high = -1e30, error = 0;
    for (std::uint32_t f = 0; f < reference.frames; ++f) {
        low = std::min<double>(low, reference.value(f, t));
        high = std::max<double>(high, reference.value(f, t));
        error += std::abs(learned.value(f, t) - reference.value(f, t));
    }
    return error / reference.frames / (high - low);
}

// The drift: the bundled walk's hip height off by several of its ranges with the original chaining,
// within half its range (its done-when) with the learned one, at the paper's N, MI and AC.
TEST(GaChaining, TheBundledWalkNoLongerDrifts) {
    const pe::motion::Reference reference = pe::motion::extract_reference(pe::motion::bundled_walk());
    auto cpu = pe::make_cpu_backend(0);
    Config config;
    config.trials = 25;
    config.chaining = Chaining::original;
    const pe::ga::Result original = pe::ga::run(*cpu, reference, config);
    config.chaining = Chaining::learned;
    const pe::ga::Result learned = pe::ga::run(*cpu, reference, config);
    double before = 0, after = 0;
    for (std::uint32_t r = 0; r < config.trials; ++r) {
        before += hip_height_error(reference, original.trials[r].learned) / config.trials;
        after += hip_height_error(reference, learned.trials[r].learned) / config.trials;
    }
    std::cout << "hip height error / range: original chaining " << before << ", learned " << after << "\n";
    EXPECT_LT(after, 0.5);
    EXPECT_LT(after, before);
}

}  // namespace
