// What the kernels assume, enforced at the Backend (an installed API) on both backends with one check: each
// child slot written once and never read as a parent in the same call, a batch used only with the backend that
// made it, initial candidate indices within 32 bits; and above it, the GA refusing a configuration whose
// indices or counters would wrap, a checkpoint whose rank order is not a permutation, and a run that cannot fit
// memory before anything of its size is allocated.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "backend.hpp"
#include "errors.hpp"
#include "ga/checkpoint.hpp"
#include "ga/engine.hpp"
#include "ga/ga.hpp"
#include "ga/problem.hpp"
#include "ql/ql.hpp"
#include "test_support.hpp"

namespace {

const pe::BatchShape kShape{3, 12, 6};

// A batch ready to breed: genes written, GA parameters set.
std::unique_ptr<pe::Batch> ready_batch(pe::Backend& backend) {
    auto batch = backend.create_batch(kShape, pe::test::random_targets(kShape.populations, kShape.genes, 6, 1, 3));
    backend.write_genes(*batch, pe::test::random_genes(kShape, 9));
    pe::GaParameters parameters;
    parameters.seed = 7;
    parameters.gene_ranges.assign(6, 2.0f);
    for (std::uint32_t p = 0; p < kShape.populations; ++p) parameters.populations.push_back({pe::Mating::blend, -1.0f, 0, pe::mutation_threshold(0.1), p});
    backend.set_ga_parameters(*batch, parameters);
    return batch;
}

template <typename Error>
void expect_refused(const std::function<void()>& call, const std::string& part) {
    try {
        call();
        ADD_FAILURE() << "accepted; expected a refusal naming: " << part;
    } catch (const Error& error) {
        EXPECT_NE(std::string(error.what()).find(part), std::string::npos) << error.what();
    }
}

void breed(pe::Backend& backend, pe::Batch& batch, const std::vector<pe::ChildRecord>& children) {
    std::vector<float> costs(children.size());
    backend.breed(batch, 1, children, costs);
}

TEST(BackendPreconditions, ASlotNamedTwiceIsRefused) {
    for (auto& backend : pe::test::both_backends()) {
        SCOPED_TRACE(backend->name());
        auto batch = ready_batch(*backend);
        // Two pairs of population 1 both write slot 7: a race between the two writers on either backend.
        const std::vector<pe::ChildRecord> twice = {{0, 6, 0, 1, 0}, {1, 7, 0, 1, 0}, {1, 8, 0, 1, 1},
                                                    {1, 7, 2, 3, 2}};
        expect_refused<pe::InputError>([&] { breed(*backend, *batch, twice); }, "slot (1, 7) is named twice");
        // The same slot number in two populations is two slots.
        EXPECT_NO_THROW(breed(*backend, *batch, {{0, 7, 0, 1, 0}, {1, 7, 0, 1, 0}, {2, 7, 0, 1, 0}}));
    }
}

TEST(BackendPreconditions, AChildThatIsAnotherChildsParentIsRefused) {
    for (auto& backend : pe::test::both_backends()) {
        SCOPED_TRACE(backend->name());
        auto batch = ready_batch(*backend);
        // Child 1 reads slot 6 while child 0 overwrites it.
        const std::vector<pe::ChildRecord> reads_a_child = {{2, 6, 0, 1, 0}, {2, 7, 6, 2, 1}};
        expect_refused<pe::InputError>([&] { breed(*backend, *batch, reads_a_child); },
                                       "child 1 of population 2 has a parent (6 or 2) that a child of the same call "
                                       "overwrites");
        // Even before its writer, and as a mother.
        expect_refused<pe::InputError>([&] { breed(*backend, *batch, {{2, 7, 0, 6, 0}, {2, 6, 1, 2, 1}}); },
                                       "child 0 of population 2 has a parent (0 or 6)");
        // Slot 6 of another population is no one's parent here.
        EXPECT_NO_THROW(breed(*backend, *batch, {{1, 6, 0, 1, 0}, {2, 7, 6, 2, 0}}));
    }
}

TEST(BackendPreconditions, ABatchOfAnotherBackendIsRefused) {
    auto backends = pe::test::both_backends();
    backends.push_back(pe::make_vulkan_backend(std::nullopt));   // a second Vulkan backend
    for (std::size_t made_by = 0; made_by < backends.size(); ++made_by) {
        auto batch = ready_batch(*backends[made_by]);
        for (std::size_t used_by = 0; used_by < backends.size(); ++used_by) {
            if (used_by == made_by) continue;
            pe::Backend& user = *backends[used_by];
            const std::string maker = backends[made_by]->name();
            const std::string part = std::string("made by ") + (maker == user.name() ? "another " : "the ") + maker +
                                     " backend, given to this " + user.name() + " backend";
            SCOPED_TRACE(part);
            std::vector<float> costs(kShape.chromosome_count());
            expect_refused<pe::InputError>([&] { user.evaluate(*batch, costs); }, part);
            expect_refused<pe::InputError>([&] { user.read_genes(*batch); }, part);
            expect_refused<pe::InputError>([&] { user.score_initial_candidates(*batch, 0, costs); }, part);
            expect_refused<pe::InputError>([&] { breed(user, *batch, {{0, 6, 0, 1, 0}}); }, part);
            expect_refused<pe::InputError>([&] { user.finish_breed(*batch, 0); }, part);
        }
        // Its own backend still takes it.
        std::vector<float> costs(kShape.chromosome_count());
        EXPECT_NO_THROW(backends[made_by]->evaluate(*batch, costs));
    }
}

TEST(BackendPreconditions, CandidateIndicesPastTwoToThe32AreRefused) {
    for (auto& backend : pe::test::both_backends()) {
        SCOPED_TRACE(backend->name());
        auto batch = ready_batch(*backend);
        std::vector<float> costs(kShape.chromosome_count());
        // Round r names candidates r x 12 .. r x 12 + 11: the last round that fits is floor(2^32 / 12) - 1.
        const std::uint32_t last = std::uint32_t((std::uint64_t(1) << 32) / 12) - 1;
        EXPECT_NO_THROW(backend->score_initial_candidates(*batch, last, costs));
        expect_refused<pe::InputError>([&] { backend->score_initial_candidates(*batch, last + 1, costs); },
                                       "round " + std::to_string(last + 1) + " of 12 candidates passes 2^32");
    }
}

TEST(GaLimits, OversampleTimesNPastTwoToThe32IsRefused) {
    pe::ga::Config config;
    config.oversample = 100;
    config.population = 42949673;   // 100 x N = 4294967300 > 2^32
    expect_refused<pe::InputError>([&] { config.validate(); },
                                   "oversample x N = 100 x 42949673 initial candidates per population pass 2^32");
    config.population = 42949672;   // 4294967200: the last index fits
    EXPECT_NO_THROW(config.validate());
    // The CLI through it, before anything is allocated.
    const pe::test::CommandResult run = pe::test::run_cli("ga --backend cpu --population 50000000 --oversample 100");
    EXPECT_EQ(run.exit_code, 2) << run.output;
    EXPECT_NE(run.output.find("pass 2^32"), std::string::npos) << run.output;
}

TEST(GaLimits, GenerationsPastTheStreamTagsAreRefused) {
    pe::ga::Config config;
    config.max_generations = 1u << 30;
    expect_refused<pe::InputError>([&] { config.validate(); }, "below 2^30");
    config.max_generations = (1u << 30) - 1;
    EXPECT_NO_THROW(config.validate());
}

TEST(GaLimits, MorePopulationsThanStreamsAreRefused) {
    auto cpu = pe::make_cpu_backend(0);
    pe::ga::Config config;
    config.trials = 1u << 17;
    config.islands.islands = 1u << 15;   // 2^32 populations of the one problem's trials
    expect_refused<pe::InputError>([&] { pe::ga::run(*cpu, pe::ga::benchmark_problem("sphere", 2), config); },
                                   "131072 problems x 32768 islands are more populations than");
}

// The candidate keys of the initial population (P x oversample x N x 8 bytes) are counted before they are
// allocated: N chosen so that the keys alone pass the host memory the batch leaves, the batch itself small.
TEST(GaLimits, TheInitialCandidatesKeysAreCountedBeforeAllocating) {
    const std::uint64_t available = pe::available_host_memory_bytes();
    const std::uint64_t n = available / (100 * 8) + 1;
    if (available == 0 || n * 100 > (std::uint64_t(1) << 32)) {
        GTEST_SKIP() << "the host's available memory (" << available << " bytes) is not within reach of the keys";
    }
    for (auto& backend : pe::test::both_backends()) {
        SCOPED_TRACE(backend->name());
        pe::ga::Config config;
        config.population = std::uint32_t(n);
        config.oversample = 100;
        config.acceptable_cost = 0;
        expect_refused<pe::ResourceError>(
            [&] { pe::ga::run(*backend, pe::ga::benchmark_problem("sphere", 1), config); },
            "from 100 x " + std::to_string(n) + " candidates for each of 1 populations needs " +
                std::to_string(n * 100 * 8 + n * 8) + " bytes of host memory");
    }
}

// popengine learn --runs 1e6: 2.5 x 10^7 populations of 320 x 6 genes, refused from the shape before learned
// chaining's targets (1.2 GB for as many runs) are built.
TEST(GaLimits, ARunLargerThanMemoryExitsThreeBeforeAllocating) {
    const pe::test::TemporaryFolder folder("popengine_learn_refused");
    const auto started = std::chrono::steady_clock::now();
    const pe::test::CommandResult run =
        pe::test::run_cli("learn --backend cpu --runs 1000000 --out " + (folder.path() / "out").string());
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    EXPECT_EQ(run.exit_code, 3) << run.output;
    EXPECT_NE(run.output.find("ga: a batch of 25000000 populations x 320 x 6 genes needs at least"), std::string::npos)
        << run.output;
    EXPECT_LT(seconds, 3.0) << "refused only after " << seconds << " s";
}

// Episode e, frame f of a QL learner draws Philox block e x ceil(F/2) + f/2, a 32-bit counter: a run whose
// iterations x steps x ceil(F/2) passes it is refused before any work, through the library and the CLI.
TEST(QlLimits, EpisodesPastTheRandomCountersAreRefused) {
    auto cpu = pe::make_cpu_backend(0);
    pe::ql::Config config;
    config.iterations = 65536;
    config.steps = 5042;   // 65536 x 5042 x 13 blocks = 4295622656 > 2^32 - 1 (5041 steps: 4294770688 fit)
    expect_refused<pe::InputError>([&] { pe::ql::run(*cpu, pe::ql::synthetic_walk(25), config); },
                                   "iterations x steps x frames is too large for the random streams (4295622656 Philox blocks");
    const pe::test::CommandResult run = pe::test::run_cli("ql --backend cpu --iterations 1000000 --steps 1000000");
    EXPECT_EQ(run.exit_code, 2) << run.output;
    EXPECT_NE(run.output.find("too large for the random streams"), std::string::npos) << run.output;
}

TEST(GaCheckpoint, AnOrderThatIsNotAPermutationIsRefusedOnResume) {
    const pe::test::TemporaryFolder folder("popengine_order_check");
    const std::string path = (folder.path() / "run.ckpt").string();
    auto cpu = pe::make_cpu_backend(0);
    const pe::ga::Problem problem = pe::ga::benchmark_problem("sphere", 4);
    pe::ga::Config config;
    config.population = 16;
    config.max_generations = 2;
    config.acceptable_cost = 0;
    config.checkpoint_path = path;
    pe::ga::run(*cpu, problem, config);
    pe::ga::Checkpoint checkpoint = pe::ga::read_checkpoint(path);
    std::vector<std::uint32_t>& order = checkpoint.populations[0].order;
    order[5] = order[3];   // slot order[3] twice, old order[5] never
    const std::uint32_t repeated = order[3];
    pe::ga::write_checkpoint(path, checkpoint);
    config.resume_from = path;
    config.checkpoint_path.clear();
    config.max_generations = 4;
    expect_refused<pe::InputError>([&] { pe::ga::run(*cpu, problem, config); },
                                   "population 0's order is not a permutation of its 16 slots (slot " +
                                       std::to_string(repeated) + " appears twice)");
}

}  // namespace
