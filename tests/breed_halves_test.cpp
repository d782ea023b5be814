// A generation bred in two halves (Backend::start_breed / finish_breed), so that the host pairs and ranks one half
// while the device breeds the other: the order rules on both backends, the engine's results with and without
// the overlap (POPENGINE_VULKAN_OVERLAP: on lavapipe the engine breeds in one submission unless it is set), and
// the Sequence's submit / wait underneath.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <span>

#include "backend.hpp"
#include "errors.hpp"
#include "ga/engine.hpp"
#include "ga/ga.hpp"
#include "ga/problem.hpp"
#include "test_support.hpp"
#include "vulkan/context.hpp"
#include "vulkan/device_time.hpp"

namespace {

const pe::BatchShape kShape{4, 12, 6};

struct Bred {
    std::unique_ptr<pe::Batch> batch;
    std::vector<pe::ChildRecord> children;   // populations 0 and 1, then 2 and 3
    std::vector<float> costs;
    std::span<const pe::ChildRecord> half(std::size_t h) const { return std::span(children).subspan(h * 8, 8); }
    std::span<float> costs_of(std::size_t h) { return std::span(costs).subspan(h * 8, 8); }
};

// Four populations; each keeps slots 0..3 and breeds 4..7 from pairs of survivors.
Bred ready_batch(pe::Backend& backend) {
    Bred bred;
    bred.batch = backend.create_batch(kShape, pe::test::random_targets(kShape.populations, kShape.genes, 6, 2, 3));
    backend.write_genes(*bred.batch, pe::test::random_genes(kShape, 9));
    pe::GaParameters parameters;
    parameters.seed = 7;
    parameters.gene_ranges.assign(6, 2.0f);
    for (std::uint32_t p = 0; p < kShape.populations; ++p) parameters.populations.push_back({pe::Mating::blend, -1.0f, 0, pe::mutation_threshold(0.1), p});
    backend.set_ga_parameters(*bred.batch, parameters);
    for (std::uint32_t p = 0; p < kShape.populations; ++p)
        for (std::uint32_t j = 0; j < 4; ++j) bred.children.push_back({p, 4 + j, j / 2, 2 + j / 2, j});
    bred.costs.resize(bred.children.size());
    return bred;
}

void expect_refused(const std::function<void()>& call, const std::string& part) {
    try {
        call();
        ADD_FAILURE() << "accepted; expected a refusal naming: " << part;
    } catch (const pe::InputError& error) {
        EXPECT_NE(std::string(error.what()).find(part), std::string::npos) << error.what();
    }
}

TEST(BreedHalves, OrderRulesHoldOnBothBackends) {
    for (auto& backend : pe::test::both_backends()) {
        SCOPED_TRACE(backend->name());
        Bred b = ready_batch(*backend);
        pe::Batch& batch = *b.batch;
        expect_refused([&] { backend->finish_breed(batch, 0); }, "half 0 is not in flight");
        expect_refused([&] { backend->start_breed(batch, 2, 1, b.half(0), b.costs_of(0)); }, "half 2 (0 or 1)");
        expect_refused([&] { backend->start_breed(batch, 1, 1, b.half(1), b.costs_of(1)); },
                       "half 1 starts only while half 0 of generation 1 is in flight");

        backend->start_breed(batch, 0, 1, b.half(1), b.costs_of(1));   // populations 2 and 3
        expect_refused([&] { backend->start_breed(batch, 0, 1, b.half(0), b.costs_of(0)); }, "finish_breed it first");
        expect_refused([&] { backend->start_breed(batch, 1, 2, b.half(0), b.costs_of(0)); }, "generation 2");
        expect_refused([&] { backend->start_breed(batch, 1, 1, b.half(0), b.costs_of(0)); },
                       "half 1's populations must follow half 0's (the last is 3)");
        // Nothing else may touch the batch meanwhile.
        std::vector<float> all(kShape.chromosome_count());
        expect_refused([&] { backend->evaluate(batch, all); }, "half 0 of a breed is in flight");
        expect_refused([&] { backend->read_genes(batch); }, "half 0 of a breed is in flight");
        backend->finish_breed(batch, 0);
        expect_refused([&] { backend->finish_breed(batch, 0); }, "half 0 is not in flight");
        EXPECT_NO_THROW(backend->read_genes(batch));
    }
}

// Both halves in flight, finished in either order: the genes and costs of one breed() of all four populations.
TEST(BreedHalves, EqualOneBreedOfBoth) {
    for (auto& backend : pe::test::both_backends()) {
        for (const bool second_first : {false, true}) {
            SCOPED_TRACE(backend->name() + (second_first ? ", half 1 finished first" : ""));
            Bred whole = ready_batch(*backend);
            backend->breed(*whole.batch, 5, whole.children, whole.costs);
            Bred halves = ready_batch(*backend);
            backend->start_breed(*halves.batch, 0, 5, halves.half(0), halves.costs_of(0));
            backend->start_breed(*halves.batch, 1, 5, halves.half(1), halves.costs_of(1));
            backend->finish_breed(*halves.batch, second_first ? 1 : 0);
            backend->finish_breed(*halves.batch, second_first ? 0 : 1);
            EXPECT_EQ(halves.costs, whole.costs);
            EXPECT_EQ(backend->read_genes(*halves.batch), backend->read_genes(*whole.batch));
            EXPECT_NE(backend->read_genes(*halves.batch), pe::test::random_genes(kShape, 9));   // it bred
        }
    }
}

// start_breed only submits and finish_breed waits: a device lost during the breed (the fault seam fails the
// first wait after it is set) surfaces in finish_breed, not before.
TEST(BreedHalves, StartSubmitsAndFinishWaits) {
    auto backend = pe::make_vulkan_backend(std::nullopt);
    Bred b = ready_batch(*backend);
    setenv("POPENGINE_INJECT_DEVICE_LOST_AFTER", "0", 1);
    EXPECT_NO_THROW(backend->start_breed(*b.batch, 0, 1, b.half(0), b.costs_of(0)));
    try {
        backend->finish_breed(*b.batch, 0);
        ADD_FAILURE() << "the lost device went unseen";
    } catch (const pe::vk::Error& error) {
        EXPECT_EQ(error.result(), VK_ERROR_DEVICE_LOST);
    }
    unsetenv("POPENGINE_INJECT_DEVICE_LOST_AFTER");
}

// Children named twice would make more pairs than a chunk has records for: refused before any record is written.
TEST(BreedHalves, ChildrenNamedTwiceBeyondTheRecordsAreRefused) {
    auto backend = pe::make_vulkan_backend(std::nullopt);
    Bred b = ready_batch(*backend);
    std::vector<pe::ChildRecord> repeated(2000, b.children[0]);   // one lone-child pair each
    std::vector<float> costs(repeated.size());
    expect_refused([&] { backend->breed(*b.batch, 1, repeated, costs); }, "slot (0, 4) is named twice");
}

pe::ga::Config islands_config() {
    pe::ga::Config config;
    config.population = 30;
    config.trials = 3;
    config.max_generations = 15;
    config.acceptable_cost = 0.0;
    config.islands.islands = 2;
    config.islands.period = 4;
    return config;
}

// A Vulkan backend made with POPENGINE_VULKAN_OVERLAP set to `value`.
std::unique_ptr<pe::Backend> vulkan_with_overlap(const char* value) {
    struct UnsetAtReturn {
        ~UnsetAtReturn() { unsetenv("POPENGINE_VULKAN_OVERLAP"); }
    } unset;
    setenv("POPENGINE_VULKAN_OVERLAP", value, 1);
    return pe::make_vulkan_backend(std::nullopt);
}

// lavapipe is a CPU device: by default one submission a generation; with the variable set, two halves; any
// other value is refused.
TEST(BreedHalves, OnlyAGpuOverlapsUnlessTheVariableSaysSo) {
    unsetenv("POPENGINE_VULKAN_OVERLAP");
    auto chosen = pe::make_vulkan_backend(std::nullopt);
    const std::string device = chosen->device_description();
    EXPECT_EQ(chosen->breeds_apart_from_host(), device.find("(CPU,") == std::string::npos) << device;
    EXPECT_TRUE(vulkan_with_overlap("1")->breeds_apart_from_host());
    EXPECT_FALSE(vulkan_with_overlap("0")->breeds_apart_from_host());
    EXPECT_FALSE(pe::make_cpu_backend(0)->breeds_apart_from_host());
    expect_refused([] { vulkan_with_overlap("yes"); }, "POPENGINE_VULKAN_OVERLAP is 'yes'; expected 1");
}

// The engine in two halves (two breed calls a generation) gets, bit for bit, what it gets in one submission a
// generation, with islands migrating between the generations.
TEST(BreedHalves, TheEngineGetsTheSameRunWithAndWithoutTheOverlap) {
    const pe::ga::Problem problem = pe::ga::benchmark_problem("rastrigin", 10);
    auto overlapped = vulkan_with_overlap("1");
    auto serial = vulkan_with_overlap("0");
    const pe::ga::Result with = pe::ga::run(*overlapped, problem, islands_config());
    const pe::ga::Result without = pe::ga::run(*serial, problem, islands_config());
    EXPECT_EQ(overlapped->op_times()[pe::Op::breed].calls, 2u * islands_config().max_generations);
    EXPECT_EQ(serial->op_times()[pe::Op::breed].calls, islands_config().max_generations);
    EXPECT_GT(with.migrants_moved, 0u);
    ASSERT_EQ(with.trials.size(), without.trials.size());
    for (std::size_t t = 0; t < with.trials.size(); ++t) {
        EXPECT_EQ(with.trials[t].cost_curve, without.trials[t].cost_curve) << "trial " << t;
        EXPECT_EQ(with.trials[t].best_genes, without.trials[t].best_genes) << "trial " << t;
    }
    EXPECT_EQ(with.evaluations, without.evaluations);
    EXPECT_EQ(with.bytes_from_backend, without.bytes_from_backend);
}

// With the overlap, a lost device fails half 0's wait while half 1 is in flight: the engine ends half 1 too and
// reports the device's error, so that the batch takes calls again (not a refusal of the half left in flight).
TEST(BreedHalves, ALostDeviceOnHalfZeroEndsHalfOneAndIsReported) {
    auto overlapped = vulkan_with_overlap("1");
    pe::ga::Engine engine(*overlapped, pe::ga::benchmark_problem("rastrigin", 10), islands_config());
    setenv("POPENGINE_INJECT_DEVICE_LOST_AFTER", "0", 1);
    try {
        engine.step();
        ADD_FAILURE() << "the lost device went unseen";
    } catch (const pe::vk::Error& error) {
        EXPECT_EQ(error.result(), VK_ERROR_DEVICE_LOST);
    }
    unsetenv("POPENGINE_INJECT_DEVICE_LOST_AFTER");
    EXPECT_EQ(overlapped->op_times()[pe::Op::breed].calls, 2u);   // both halves started
    EXPECT_NO_THROW(engine.step());
}

// Underneath: a Sequence submitted is waited for once, and not submitted again before that.
TEST(SequenceSubmit, IsWaitedForOnceAndNotResubmittedBeforeThat) {
    pe::vk::Context context;
    pe::vk::Sequence sequence(context);
    EXPECT_THROW(sequence.wait(), pe::vk::Error);
    sequence.submit();
    EXPECT_TRUE(sequence.pending());
    EXPECT_THROW(sequence.submit(), pe::vk::Error);
    sequence.wait();
    EXPECT_FALSE(sequence.pending());
    EXPECT_THROW(sequence.wait(), pe::vk::Error);
    sequence.run();
    sequence.submit();   // destroyed while pending: the destructor waits
}

// Device time with submissions that overlap, finished in either order: each tick some submission ran counts once.
TEST(SequenceSubmit, OverlappingSubmissionsCountTheirTicksOnce) {
    pe::vk::BusyTicks busy;
    EXPECT_EQ(busy.add(100, 200), 100u);
    EXPECT_EQ(busy.add(150, 260), 60u);    // overlaps the first's last 50
    EXPECT_EQ(busy.add(170, 240), 0u);     // inside what ran already
    EXPECT_EQ(busy.add(300, 310), 10u);    // after a gap
    EXPECT_EQ(busy.add(400, 500), 100u);   // a second half waited for before the first half...
    EXPECT_EQ(busy.add(350, 450), 50u);    // ...that started earlier
    EXPECT_EQ(busy.add(250, 420), 80u);    // 170 long, of which 250-260, 300-310 and 350-420 ran already
}

}  // namespace
