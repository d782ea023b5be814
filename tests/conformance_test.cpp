// The backend conformance table (in the spirit of ggml's test-backend-ops): every GA operation and QL learning, in a list of
// (op, shape, parameters) cases, run on the CPU backend and on the Vulkan backend, the Vulkan results compared
// with the CPU's by the one "backends agree" rule (tests/test_support.hpp): every gene and every cost bit for bit
// on lavapipe (which never fuses, like the C++ built with -ffp-contract=off); on any other device genes exactly
// and costs within their division's and square root's ULP, each op's largest difference recorded. "chunk" cases
// run the Vulkan backend under the tile-plan seam (POPENGINE_CAP_*), so that a small batch is split over several
// buffers, bindings and dispatches as a batch beyond the device's limits is; "split" cases make one population
// span several bindings and dispatches, as a population of 10^6 x 150 does on lavapipe.
// "staging" cases run the whole table again under the discrete-memory seam (POPENGINE_VULKAN_DISCRETE_MEMORY):
// genes in memory the host cannot map, staging copies, flushes and invalidates, as on a discrete GPU.
// "breed_halves" cases breed in two halves both in flight (the engine's overlap of host and device work), and
// match the CPU's breed of every population in one call.
#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <numeric>
#include <random>
#include <span>

#include "backend.hpp"
#include "backend_ql.hpp"
#include "backends/vulkan_batch_plan.hpp"
#include "errors.hpp"
#include "test_support.hpp"

namespace {

using pe::BatchShape;
using pe::CostKind;

// breed_halves: the breed in two halves of the populations, both in flight at once (Backend::start_breed), against
// the CPU's breed of all in one call.
enum class Op { evaluate, init_score, init_write, breed, migrate, evaluate_some, breed_halves };

struct Case {
    std::string name;
    Op op;
    BatchShape shape;
    std::uint32_t transforms;
    CostKind cost = CostKind::mean_absolute;
    std::uint32_t mating = 2;
    float blend_rate = -1.0f;
    double mutation_rate = 0.05;
    double binding_populations = 0;   // under the chunk seam: populations to a binding; 0: no seam
    bool staging = false;
    bool minimum_limits = false;      // under the specification's minimum limits (POPENGINE_VULKAN_MINIMUM_LIMITS)
};

void PrintTo(const Case& c, std::ostream* out) { *out << c.name; }

// What an operation leaves behind: every gene (chromosome-major) and every cost it reports or stores.
struct Outcome {
    std::vector<float> genes;
    std::vector<float> costs;
};

pe::GaParameters parameters_for(const Case& c) {
    pe::GaParameters parameters;
    parameters.seed = 0x1234567890ull + c.shape.genes;
    // Every population and transform its own gene range.
    for (std::uint32_t p = 0; p < c.shape.populations; ++p) {
        parameters.populations.push_back(
            {pe::Mating(c.mating), c.blend_rate, p * c.transforms, pe::mutation_threshold(c.mutation_rate), 40 + 3 * p});
        for (std::uint32_t t = 0; t < c.transforms; ++t) parameters.gene_ranges.push_back(2.5f + p + 0.75f * t);
    }
    return parameters;
}

// As the GA driver makes them: survivors in the first `kept` slots, children 2k and 2k+1 from pair k, and, to
// reach the lone-child paths, population 0's first pair with its first child left out.
std::vector<pe::ChildRecord> children_for(const BatchShape& shape, std::uint32_t seed) {
    std::mt19937 rng(seed);
    const std::uint32_t kept = shape.chromosomes / 2 + 1;
    std::uniform_int_distribution<std::uint32_t> survivor(0, kept - 1);
    std::vector<pe::ChildRecord> children;
    for (std::uint32_t p = 0; p < shape.populations; ++p) {
        std::uint32_t father = 0, mother = 0;
        for (std::uint32_t j = 0; kept + j < shape.chromosomes; ++j) {
            if (j % 2 == 0) {
                father = survivor(rng);
                mother = survivor(rng);
            }
            if (p == 0 && j == 0 && shape.chromosomes - kept > 2) continue;
            children.push_back({p, kept + j, father, mother, j});
        }
    }
    return children;
}

std::vector<pe::Migration> migrations_for(const BatchShape& shape) {
    std::vector<pe::Migration> moves;
    for (std::uint32_t p = 0; p < shape.populations; ++p) {
        const std::uint32_t to = (p + 1) % shape.populations;
        moves.push_back({p, 0, to, shape.chromosomes - 1});
        moves.push_back({p, shape.chromosomes / 2, to, shape.chromosomes - 2});
    }
    return moves;
}

Outcome run_case(pe::Backend& backend, const Case& c) {
    const BatchShape& shape = c.shape;
    // Migrants move between populations of one problem: one targets row for all.
    const std::uint32_t rows = c.op == Op::migrate ? 1 : 3;
    auto batch = backend.create_batch(shape, pe::test::random_targets(shape.populations, shape.genes, c.transforms,
                                                                      rows, 11, c.cost));
    backend.write_genes(*batch, pe::test::random_genes(shape, 17, 4.0f));
    backend.set_ga_parameters(*batch, parameters_for(c));
    Outcome outcome;
    std::vector<float> costs(shape.chromosome_count());
    switch (c.op) {
        case Op::evaluate: break;
        case Op::evaluate_some: {
            // Every other population and the last: runs of one, and of two where the last follows.
            std::vector<std::uint32_t> some;
            for (std::uint32_t p = 0; p < shape.populations; ++p)
                if (p % 2 == 0 || p + 1 == shape.populations) some.push_back(p);
            outcome.costs.resize(some.size() * shape.chromosomes);
            backend.evaluate_populations(*batch, some, outcome.costs);
            break;
        }
        case Op::init_score: backend.score_initial_candidates(*batch, 1, costs); outcome.costs = costs; break;
        case Op::init_write: {
            std::vector<std::uint32_t> chosen(shape.chromosome_count());
            for (std::size_t i = 0; i < chosen.size(); ++i) chosen[i] = std::uint32_t((i * 7919) % (2 * shape.chromosomes));
            backend.write_initial_population(*batch, chosen, costs);
            outcome.costs = costs;
            break;
        }
        case Op::breed: {
            const std::vector<pe::ChildRecord> children = children_for(shape, 5);
            std::vector<float> child_costs(children.size());
            backend.breed(*batch, 3, children, child_costs);
            outcome.costs = child_costs;
            break;
        }
        case Op::breed_halves: {
            const std::vector<pe::ChildRecord> children = children_for(shape, 5);
            std::vector<float> child_costs(children.size());
            const auto second = std::size_t(std::find_if(children.begin(), children.end(), [&](const pe::ChildRecord& child) {
                                                return child.population >= shape.populations / 2;
                                            }) - children.begin());
            const std::span<const pe::ChildRecord> all(children);
            const std::span<float> costs_out(child_costs);
            backend.start_breed(*batch, 0, 3, all.first(second), costs_out.first(second));
            backend.start_breed(*batch, 1, 3, all.subspan(second), costs_out.subspan(second));
            backend.finish_breed(*batch, 1);
            backend.finish_breed(*batch, 0);
            outcome.costs = child_costs;
            break;
        }
        case Op::migrate: backend.migrate(*batch, migrations_for(shape)); break;
    }
    outcome.genes = backend.read_genes(*batch);
    backend.evaluate(*batch, costs);
    outcome.costs.insert(outcome.costs.end(), costs.begin(), costs.end());
    return outcome;
}

// The seams' variables a case sets, unset when it ends: ctest runs each case in a process of its own, a plain run
// of the test binary does not.
struct SeamVariables {
    ~SeamVariables() {
        for (const char* name : {"POPENGINE_CAP_BINDING_BYTES", "POPENGINE_CAP_ALLOCATION_BYTES",
                                 "POPENGINE_CAP_WORKGROUPS", "POPENGINE_VULKAN_DISCRETE_MEMORY",
                                 "POPENGINE_VULKAN_MINIMUM_LIMITS", "POPENGINE_VULKAN_SUBMIT_WORK"}) {
            unsetenv(name);
        }
    }
};

// The Vulkan backend's own tile layout for `shape` (its tile width follows the device).
pe::TileLayout vulkan_layout(const BatchShape& shape) {
    auto vulkan = pe::make_vulkan_backend(std::nullopt);
    return vulkan->create_batch(shape, pe::test::random_targets(shape.populations, shape.genes, 1, 1, 1))->layout();
}

// The chunk seam's limits: `binding_populations` populations to a binding, three to a buffer, one population's
// tiles to a dispatch.
void set_chunk_caps(const BatchShape& shape, double binding_populations) {
    const pe::TileLayout layout = vulkan_layout(shape);
    const std::uint64_t population_bytes = std::uint64_t(layout.tiles_per_population) * layout.tile_floats() * 4;
    const auto binding = std::uint64_t(binding_populations * double(population_bytes));
    setenv("POPENGINE_CAP_BINDING_BYTES", std::to_string(binding).c_str(), 1);
    setenv("POPENGINE_CAP_ALLOCATION_BYTES", std::to_string(3 * population_bytes).c_str(), 1);
    setenv("POPENGINE_CAP_WORKGROUPS", std::to_string(layout.tiles_per_population).c_str(), 1);
}

// A case's op as the agreement table names it: the operation, its cost, mating and mutation where they are not
// the defaults, and the seam it runs under; the shape is named apart.
std::string op_name(const Case& c) {
    const char* ops[] = {"evaluate", "init_score", "init_write", "breed", "migrate", "evaluate_some", "breed_halves"};
    const char* matings[] = {"two-point", "uniform", "blend"};
    std::string name = ops[int(c.op)];
    if (c.cost == CostKind::root_mean_square) name += " rmse";
    if (c.op == Op::breed || c.op == Op::breed_halves) {
        name += std::string(" ") + matings[c.mating] + (c.mating == 2 && c.blend_rate >= 0 ? " fixed b" : "");
        if (c.mutation_rate != 0.05) name += " mutation " + std::to_string(c.mutation_rate).substr(0, 4);
    }
    if (c.binding_populations > 0) name += c.binding_populations >= 1 ? " (chunk seam)" : " (split seam)";
    if (c.staging) name += " (staging seam)";
    return name;
}

std::string shape_name(const BatchShape& shape) {
    return "P" + std::to_string(shape.populations) + " N" + std::to_string(shape.chromosomes) + " G" +
           std::to_string(shape.genes);
}

// The rule's measure: the number of floats from one value to the other, counted by hand.
TEST(AgreementRule, UlpDistanceCountsTheFloatsBetween) {
    using pe::test::ulp_distance;
    EXPECT_EQ(ulp_distance(1.0f, 1.0f), 0u);
    EXPECT_EQ(ulp_distance(1.0f, std::nextafter(1.0f, 2.0f)), 1u);
    EXPECT_EQ(ulp_distance(std::nextafter(1.0f, 0.0f), std::nextafter(1.0f, 2.0f)), 2u);
    EXPECT_EQ(ulp_distance(-0.0f, 0.0f), 0u);
    const float smallest = std::numeric_limits<float>::denorm_min();
    EXPECT_EQ(ulp_distance(-smallest, smallest), 2u);   // -d, 0, d
    EXPECT_EQ(ulp_distance(-1.0f, 1.0f), 2u * 0x3F800000u);
    EXPECT_EQ(ulp_distance(std::nanf(""), 1.0f), std::uint64_t(1) << 32);
}

// On llvmpipe one ULP fails an op whatever its bound; elsewhere the bound decides, and a run is only reported.
TEST(AgreementRule, OneUlpFailsOnLlvmpipeAndTheBoundDecidesElsewhere) {
    // Kept out of gpu-check.sh's table: these values are made up.
    const char* log = std::getenv("POPENGINE_AGREEMENT_LOG");
    const std::string kept = log ? log : "";
    unsetenv("POPENGINE_AGREEMENT_LOG");
    struct Restore {
        const std::string& path;
        ~Restore() {
            if (!path.empty()) setenv("POPENGINE_AGREEMENT_LOG", path.c_str(), 1);
        }
    } restore{kept};
    auto vulkan = pe::make_vulkan_backend(std::nullopt);
    const std::vector<float> cpu = {1.0f, 2.0f}, off = {1.0f, std::nextafter(2.0f, 3.0f)};
    if (pe::test::agrees_bit_for_bit(*vulkan)) {
        EXPECT_NONFATAL_FAILURE(pe::test::expect_backends_agree(*vulkan, "op", "shape", cpu, off, pe::test::kOneDivision),
                                "llvmpipe must agree bit for bit");
    } else {
        EXPECT_NONFATAL_FAILURE(pe::test::expect_backends_agree(*vulkan, "op", "shape", cpu, off, pe::test::kExactOp),
                                "differs from the CPU's by up to 1 ULP");
        EXPECT_EQ(pe::test::expect_backends_agree(*vulkan, "op", "shape", cpu, off, pe::test::kWholeRun), 1u);
    }
    EXPECT_EQ(pe::test::expect_backends_agree(*vulkan, "op", "shape", cpu, cpu, pe::test::kExactOp), 0u);
}

std::vector<Case> conformance_cases() {
    std::vector<Case> cases;
    const struct {
        const char* name;
        BatchShape shape;
        std::uint32_t transforms;
    } shapes[] = {{"clustered_P7_N20_G6", {7, 20, 6}, 6},
                  {"whole_P2_N64_G150", {2, 64, 150}, 6},
                  {"odd_P3_N11_G45", {3, 11, 45}, 5},
                  {"lanes_P1_N300_G30", {1, 300, 30}, 3}};
    const struct {
        const char* name;
        std::uint32_t mating;
        float blend_rate;
    } matings[] = {{"two_point", 0, -1.0f}, {"uniform", 1, -1.0f}, {"blend_fixed", 2, 0.3f}, {"blend_per_gene", 2, -1.0f}};
    for (const auto& s : shapes) {
        const std::string shape = s.name;
        cases.push_back({"evaluate_mae_" + shape, Op::evaluate, s.shape, s.transforms});
        cases.push_back({"evaluate_rmse_" + shape, Op::evaluate, s.shape, s.transforms, CostKind::root_mean_square});
        cases.push_back({"init_score_" + shape, Op::init_score, s.shape, s.transforms});
        cases.push_back({"init_write_" + shape, Op::init_write, s.shape, s.transforms, CostKind::root_mean_square});
        cases.push_back({"migrate_" + shape, Op::migrate, s.shape, s.transforms});
        cases.push_back({"evaluate_some_" + shape, Op::evaluate_some, s.shape, s.transforms});
        for (const auto& m : matings) {
            cases.push_back({"breed_" + std::string(m.name) + "_" + shape, Op::breed, s.shape, s.transforms,
                             CostKind::mean_absolute, m.mating, m.blend_rate});
        }
        if (s.shape.populations >= 2) cases.push_back({"breed_halves_" + shape, Op::breed_halves, s.shape, s.transforms});
    }
    // Two-point crossover's short chromosomes, where the cuts cannot be drawn as for longer ones.
    for (std::uint32_t genes : {1u, 2u, 3u}) {
        cases.push_back({"breed_two_point_G" + std::to_string(genes), Op::breed, {2, 16, genes}, 1});
        cases.back().mating = 0;
    }
    const BatchShape whole{2, 64, 150};
    cases.push_back({"breed_no_mutation_whole", Op::breed, whole, 6, CostKind::mean_absolute, 2, -1.0f, 0.0});
    cases.push_back({"breed_every_gene_mutates_whole", Op::breed, whole, 6, CostKind::mean_absolute, 0, -1.0f, 1.0});
    cases.push_back({"breed_rmse_whole", Op::breed, whole, 6, CostKind::root_mean_square, 1, -1.0f, 0.2});
    // The cost kernel over tile widths and odd sizes: N not a multiple of any tile width, G = 6 (a cluster) and
    // 150 (a whole cycle), P = 1 and many.
    const struct {
        BatchShape shape;
        std::uint32_t transforms;
    } cost_shapes[] = {{{1, 1, 6}, 6},     {{1, 100, 150}, 6}, {{3, 37, 150}, 6}, {{25, 320, 6}, 6},
                       {{500, 13, 6}, 6}, {{2, 1000, 150}, 6}, {{4, 65, 150}, 6}, {{1, 333, 6}, 2}};
    for (const auto& s : cost_shapes) {
        const std::string shape = "P" + std::to_string(s.shape.populations) + "_N" + std::to_string(s.shape.chromosomes) +
                                  "_G" + std::to_string(s.shape.genes);
        cases.push_back({"evaluate_mae_" + shape, Op::evaluate, s.shape, s.transforms});
        cases.push_back({"evaluate_rmse_" + shape, Op::evaluate, s.shape, s.transforms, CostKind::root_mean_square});
    }
    // Under the chunk seam: two populations to a binding ("chunk"), or half of one ("split").
    const struct {
        const char* name;
        BatchShape shape;
        double binding_populations;
    } seams[] = {{"_chunk_P9_N40_G24", {9, 40, 24}, 2},
                 {"_split_P3_N40_G24", {3, 40, 24}, 0.5},
                 // G < 8: more bytes of pair records a slot than of genes, so the records set the chunks.
                 {"_chunk_P9_N40_G6", {9, 40, 6}, 2},
                 {"_split_P3_N40_G6", {3, 40, 6}, 0.5}};
    for (const auto& seam : seams) {
        const std::size_t first = cases.size();
        for (Op op : {Op::evaluate, Op::init_score, Op::init_write, Op::migrate, Op::evaluate_some, Op::breed_halves}) {
            const char* names[] = {"evaluate", "init_score", "init_write", "breed", "migrate", "evaluate_some",
                                   "breed_halves"};
            cases.push_back({names[int(op)] + std::string(seam.name), op, seam.shape, 6});
        }
        for (const auto& m : matings) {
            cases.push_back({"breed_" + std::string(m.name) + seam.name, Op::breed, seam.shape, 6,
                             CostKind::mean_absolute, m.mating, m.blend_rate});
        }
        for (std::size_t i = first; i < cases.size(); ++i) cases[i].binding_populations = seam.binding_populations;
    }
    // The longest chromosomes llvmpipe runs (kLlvmpipeLargestChromosome): a benchmark's and a whole motion's.
    for (const auto& [genes, transforms] : {std::pair{16384u, 1u}, std::pair{16380u, 6u}}) {
        const std::string shape = "P1_N8_G" + std::to_string(genes);
        for (const auto& m : matings) {
            cases.push_back({"breed_" + std::string(m.name) + "_" + shape, Op::breed, {1, 8, genes}, transforms,
                             CostKind::mean_absolute, m.mating, m.blend_rate});
        }
        cases.push_back({"init_score_" + shape, Op::init_score, {1, 8, genes}, transforms});
    }
    return cases;
}

class Conformance : public testing::TestWithParam<Case> {};

// One case's genes and costs by the backends-agree rule (test_support.hpp).
void expect_case_agrees(const pe::Backend& vulkan, const Case& c, const Outcome& expected, const Outcome& actual) {
    const std::string op = op_name(c);
    pe::test::expect_backends_agree(vulkan, op + " genes", shape_name(c.shape), expected.genes, actual.genes,
                                    pe::test::kExactOp);
    pe::test::expect_backends_agree(vulkan, op + " costs", shape_name(c.shape), expected.costs, actual.costs,
                                    pe::test::cost_bound(c.cost));
}

TEST_P(Conformance, VulkanMatchesCpu) {
    const Case& c = GetParam();
    auto cpu = pe::make_cpu_backend(0);
    Case oracle = c;
    if (c.op == Op::breed_halves) oracle.op = Op::breed;
    const Outcome expected = run_case(*cpu, oracle);
    const SeamVariables unset_at_end;
    if (c.binding_populations > 0) set_chunk_caps(c.shape, c.binding_populations);
    if (c.staging) setenv("POPENGINE_VULKAN_DISCRETE_MEMORY", "1", 1);
    if (c.minimum_limits) setenv("POPENGINE_VULKAN_MINIMUM_LIMITS", "1", 1);
    auto vulkan = pe::make_vulkan_backend(std::nullopt);
    const Outcome actual = run_case(*vulkan, c);
    expect_case_agrees(*vulkan, c, expected, actual);
}

// A case must change something, or agreeing would prove nothing: breeding and migration rewrite genes, the
// initial population writes them, and scoring and evaluation give costs that are not all alike.
TEST_P(Conformance, TheCaseDoesWork) {
    const Case& c = GetParam();
    auto cpu = pe::make_cpu_backend(0);
    const Outcome outcome = run_case(*cpu, c);
    const std::vector<float> written = pe::test::random_genes(c.shape, 17, 4.0f);
    if (c.op == Op::breed || c.op == Op::breed_halves || c.op == Op::migrate || c.op == Op::init_write) {
        EXPECT_NE(outcome.genes, written);
    }
    else {
        EXPECT_EQ(outcome.genes, written);
    }
    if (c.shape.chromosome_count() > 1) {
        EXPECT_NE(*std::min_element(outcome.costs.begin(), outcome.costs.end()),
                  *std::max_element(outcome.costs.begin(), outcome.costs.end()));
    }
}

// Long chromosomes, where llvmpipe's shader loops (65,535 iterations an invocation, about three a gene in the
// breed) once silently cut the breed and cost short: the Vulkan backend matches the CPU (bit for bit on llvmpipe)
// or, on llvmpipe past kLlvmpipeLargestChromosome, refuses the batch naming the limit. A few chromosomes, one
// generation: fast enough for CI.
class LongChromosomes : public testing::TestWithParam<Case> {};

TEST_P(LongChromosomes, VulkanMatchesCpuOrRefusesNamingTheLimit) {
    const Case& c = GetParam();
    auto cpu = pe::make_cpu_backend(0);
    const Outcome expected = run_case(*cpu, c);
    auto vulkan = pe::make_vulkan_backend(std::nullopt);
    const bool llvmpipe = vulkan->device_description().find("llvmpipe") != std::string::npos;
    if (!llvmpipe || c.shape.genes <= pe::kLlvmpipeLargestChromosome) {
        const Outcome actual = run_case(*vulkan, c);
        expect_case_agrees(*vulkan, c, expected, actual);
        return;
    }
    try {
        run_case(*vulkan, c);
        FAIL() << "llvmpipe ran a chromosome of " << c.shape.genes << " genes";
    } catch (const pe::InputError& error) {
        EXPECT_NE(std::string(error.what()).find("65,535"), std::string::npos) << error.what();
        EXPECT_NE(std::string(error.what()).find(std::to_string(c.shape.genes) + " genes"), std::string::npos)
            << error.what();
    }
}

INSTANTIATE_TEST_SUITE_P(Table, LongChromosomes,
                         testing::Values(Case{"breed_G16000", Op::breed, {1, 4, 16000}, 1},
                                         Case{"breed_G20000", Op::breed, {1, 4, 20000}, 1},
                                         Case{"init_score_G30000", Op::init_score, {1, 4, 30000}, 1},
                                         Case{"breed_G30000", Op::breed, {1, 4, 30000}, 1},
                                         Case{"breed_walk_G36000", Op::breed, {1, 4, 36000}, 6}),
                         [](const testing::TestParamInfo<Case>& info) { return info.param.name; });

std::vector<Case> staging_cases() {
    std::vector<Case> cases = conformance_cases();
    for (Case& c : cases) {
        c.name = "staging_" + c.name;
        c.staging = true;
    }
    return cases;
}

// The table on a device as tight as the Vulkan specification lets one be: 2^27-byte bindings, 2^30-byte
// allocations, 65,535 workgroups, 128 invocations a workgroup, 256-byte offset alignment and flush granularity.
// Not the chunk seam's cases, whose bindings of a few hundred bytes cannot hold 256-byte-aligned chunks.
std::vector<Case> minimum_limits_cases() {
    std::vector<Case> cases;
    for (Case c : conformance_cases()) {
        if (c.binding_populations > 0) continue;
        c.name = "minimum_limits_" + c.name;
        c.minimum_limits = true;
        cases.push_back(c);
    }
    return cases;
}

// On one backend, the named populations' costs are those rows of evaluate()'s, and a bad list names its fault.
class EvaluatePopulations : public testing::TestWithParam<std::string> {};

TEST_P(EvaluatePopulations, AreTheNamedRowsOfEvaluate) {
    auto backend = GetParam() == "cpu" ? pe::make_cpu_backend(0) : pe::make_vulkan_backend(std::nullopt);
    const BatchShape shape{6, 37, 24};
    auto batch = backend->create_batch(shape, pe::test::random_targets(shape.populations, shape.genes, 6, 3, 11));
    backend->write_genes(*batch, pe::test::random_genes(shape, 17, 4.0f));
    std::vector<float> all(shape.chromosome_count());
    backend->evaluate(*batch, all);
    const std::vector<std::uint32_t> named = {1, 2, 5};
    std::vector<float> some(named.size() * shape.chromosomes);
    backend->evaluate_populations(*batch, named, some);
    for (std::size_t i = 0; i < named.size(); ++i) {
        for (std::uint32_t c = 0; c < shape.chromosomes; ++c) {
            ASSERT_EQ(some[i * shape.chromosomes + c], all[named[i] * shape.chromosomes + c]) << named[i] << ", " << c;
        }
    }
    std::vector<float> two(2 * shape.chromosomes);
    for (const std::vector<std::uint32_t>& bad : std::vector<std::vector<std::uint32_t>>{{2, 1}, {3, 3}, {0, 6}}) {
        EXPECT_THROW(backend->evaluate_populations(*batch, bad, two), pe::InputError);
    }
    EXPECT_THROW(backend->evaluate_populations(*batch, named, two), pe::InputError);   // 3 populations, 2 rows
}

INSTANTIATE_TEST_SUITE_P(Backends, EvaluatePopulations, testing::Values("cpu", "vulkan"));

INSTANTIATE_TEST_SUITE_P(Table, Conformance, testing::ValuesIn(conformance_cases()),
                         [](const testing::TestParamInfo<Case>& info) { return info.param.name; });
INSTANTIATE_TEST_SUITE_P(Staging, Conformance, testing::ValuesIn(staging_cases()),
                         [](const testing::TestParamInfo<Case>& info) { return info.param.name; });
INSTANTIATE_TEST_SUITE_P(MinimumLimits, Conformance, testing::ValuesIn(minimum_limits_cases()),
                         [](const testing::TestParamInfo<Case>& info) { return info.param.name; });

// QL learn in the same table's spirit: every learner's errors, greedy policy and Q table, CPU vs Vulkan.
struct QlCase {
    std::string name;
    std::uint32_t frames, transforms, max_actions, characters, iterations, steps;
    float trace_cut = 0.0f;
    // Every transformation has max_actions actions, so a learner's loops are as long as the shape allows.
    bool every_action = false;
    // Under POPENGINE_VULKAN_SUBMIT_WORK=1: every slice of every iteration a submit of its own.
    bool submit_per_slice = false;
};

void PrintTo(const QlCase& c, std::ostream* out) { *out << c.name; }

pe::QlProblem ql_problem_for(const QlCase& c) {
    std::mt19937 rng(c.frames * 31 + c.transforms);
    std::uniform_real_distribution<float> step(-2.0f, 2.0f);
    pe::QlProblem problem;
    problem.frames = c.frames;
    problem.transforms = c.transforms;
    problem.max_actions = c.max_actions;
    problem.start.resize(c.transforms);
    for (float& v : problem.start) v = 5.0f * step(rng);
    for (std::uint32_t f = 0; f < c.frames; ++f)
        for (std::uint32_t t = 0; t < c.transforms; ++t)
            problem.original.push_back((f ? problem.original[(f - 1) * c.transforms + t] : problem.start[t]) + step(rng));
    for (std::uint32_t t = 0; t < c.transforms; ++t) {
        const std::uint32_t count = c.every_action ? c.max_actions : 2 + t % (c.max_actions - 1);
        problem.action_counts.push_back(count);
        for (std::uint32_t a = 0; a < c.max_actions; ++a) {
            problem.action_values.push_back(a < count ? -2.0f + 4.0f * float(a) / float(count - 1) : 0.0f);
        }
    }
    return problem;
}

pe::QlLearned learn_case(pe::Backend& backend, const QlCase& c) {
    pe::QlSchedule schedule;
    schedule.characters = c.characters;
    schedule.iterations = c.iterations;
    schedule.end_iteration = c.iterations;
    schedule.steps = c.steps;
    schedule.trace_cut = c.trace_cut;
    schedule.seed = 77;
    schedule.keep_q_tables = true;
    return backend.learn_ql(ql_problem_for(c), schedule);
}

class QlConformance : public testing::TestWithParam<QlCase> {};

TEST_P(QlConformance, VulkanMatchesCpu) {
    const QlCase& c = GetParam();
    auto cpu = pe::make_cpu_backend(0);
    const SeamVariables unset_at_end;
    if (c.submit_per_slice) setenv("POPENGINE_VULKAN_SUBMIT_WORK", "1", 1);
    auto vulkan = pe::make_vulkan_backend(std::nullopt);
    const pe::QlLearned expected = learn_case(*cpu, c);
    const pe::QlLearned actual = learn_case(*vulkan, c);
    const std::string shape = "F" + std::to_string(c.frames) + " T" + std::to_string(c.transforms) + " A" +
                              std::to_string(c.max_actions) + " B" + std::to_string(c.characters);
    // Q updates are adds and multiplies, but epsilon's schedule divides, and one exploration that flips changes a
    // learner's table from there on: reported, bounded only on llvmpipe.
    const pe::test::AgreementBound learning{std::nullopt, "an exploration flipped by epsilon's division"};
    pe::test::expect_backends_agree(*vulkan, "ql learner errors", shape, expected.learner_errors,
                                    actual.learner_errors, learning);
    pe::test::expect_backends_agree(*vulkan, "ql Q values", shape, expected.q_tables, actual.q_tables, learning);
    if (pe::test::agrees_bit_for_bit(*vulkan)) {
        EXPECT_EQ(expected.policies, actual.policies);
    }
    EXPECT_NE(*std::min_element(expected.q_tables.begin(), expected.q_tables.end()), 0.0f) << "the case learned nothing";
}

INSTANTIATE_TEST_SUITE_P(Table, QlConformance,
                         testing::Values(QlCase{"ql_F25_T6_A11_B9", 25, 6, 11, 9, 3, 5},
                                         QlCase{"ql_F40_T2_A40_B17", 40, 2, 40, 17, 2, 4},
                                         QlCase{"ql_trace_cut_F60_T3_A5_B8", 60, 3, 5, 8, 2, 3, 1e-3f},
                                         // One episode loops F + F x (A - 1) + F(F + 1)/2 = 71,570 times, past
                                         // lavapipe's 65,535: each runs over two dispatches.
                                         QlCase{"ql_split_episodes_F340_T2_A40_B9", 340, 2, 40, 9, 2, 2, 0.0f, true},
                                         // The roll-out alone loops 1600 x 40 = 64,000 times (with the policy's
                                         // 1600 more, past the limit), and so does zeroing the tables.
                                         QlCase{"ql_split_rollout_F1600_T1_A40_B8", 1600, 1, 40, 8, 1, 1, 1e-3f, true},
                                         // Submits of bounded work: the same results from a submit per slice.
                                         QlCase{"ql_submit_per_slice_F25_T6_A11_B9", 25, 6, 11, 9, 3, 5, 0.0f, false, true},
                                         QlCase{"ql_submit_per_slice_split_episodes_F340_T2_A40_B9", 340, 2, 40, 9, 2, 2,
                                                0.0f, true, true}),
                         [](const testing::TestParamInfo<QlCase>& info) { return info.param.name; });

}  // namespace
