// The built-in benchmark problems (kernels/problems/, ga/problem.hpp): their kernels' costs against the textbook
// formulas in double precision, the GA reaching each known optimum on both backends, the backends agreeing bit for
// bit (on lavapipe), and the errors of impossible problems.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <memory>
#include <numbers>
#include <random>

#include <nlohmann/json.hpp>

#include "backend.hpp"
#include "errors.hpp"
#include "ga/ga.hpp"
#include "ga/problem.hpp"
#include "test_support.hpp"

namespace {

using Formula = std::function<double(const std::vector<double>&)>;

// The textbook definitions, independent of the kernels' single-precision reductions and polynomials.
double sphere(const std::vector<double>& x) {
    double sum = 0;
    for (double v : x) sum += v * v;
    return sum;
}
double rastrigin(const std::vector<double>& x) {
    double sum = 10.0 * double(x.size());
    for (double v : x) sum += v * v - 10.0 * std::cos(2.0 * std::numbers::pi * v);
    return sum;
}
double rosenbrock(const std::vector<double>& x) {
    double sum = 0;
    for (std::size_t i = 0; i + 1 < x.size(); ++i) sum += 100.0 * std::pow(x[i + 1] - x[i] * x[i], 2) + std::pow(1.0 - x[i], 2);
    return sum;
}
double ackley(const std::vector<double>& x) {
    double squares = 0, cosines = 0;
    for (double v : x) {
        squares += v * v;
        cosines += std::cos(2.0 * std::numbers::pi * v);
    }
    const double n = double(x.size());
    return -20.0 * std::exp(-0.2 * std::sqrt(squares / n)) - std::exp(cosines / n) + 20.0 + std::numbers::e;
}

const std::map<std::string, Formula>& formulas() {
    static const std::map<std::string, Formula> all = {
        {"sphere", sphere}, {"rastrigin", rastrigin}, {"rosenbrock", rosenbrock}, {"ackley", ackley}};
    return all;
}

using pe::test::both_backends;

// The costs `backend` gives `chromosomes` of `genes` genes of the benchmark.
std::vector<float> kernel_costs(pe::Backend& backend, const pe::ga::Problem& problem, const std::vector<float>& genes) {
    pe::Targets targets;
    targets.problem = problem.kernels;
    targets.transforms = 1;
    targets.genes = problem.genes;
    targets.row_floats = 1;
    targets.rows = {0.0f};
    targets.row_of_population = {0};
    const pe::BatchShape shape{1, std::uint32_t(genes.size() / problem.genes), problem.genes};
    auto batch = backend.create_batch(shape, targets);
    backend.write_genes(*batch, genes);
    std::vector<float> costs(shape.chromosomes);
    backend.evaluate(*batch, costs);
    return costs;
}

// Within 2e-5 of the formula relative to the cost's largest term (Ackley's 20, Rastrigin's 10 per gene): the
// kernels sum in single precision.
TEST(Problems, KernelCostsMatchTheTextbookFormulas) {
    for (const pe::ga::Benchmark& benchmark : pe::ga::benchmarks()) {
        const pe::ga::Problem problem = pe::ga::benchmark_problem(benchmark.name, 7);
        std::mt19937 rng(11);
        std::uniform_real_distribution<float> value(-benchmark.gene_range, benchmark.gene_range);
        std::vector<float> genes(std::size_t(40) * problem.genes);
        for (float& g : genes) g = value(rng);
        std::fill(genes.begin(), genes.begin() + problem.genes, benchmark.optimum);   // chromosome 0 at x*
        const double scale = benchmark.name == "ackley" ? 20.0 : benchmark.name == "rastrigin" ? 70.0 : 1.0;
        for (auto& backend : both_backends()) {
            const std::vector<float> costs = kernel_costs(*backend, problem, genes);
            for (std::size_t c = 0; c < costs.size(); ++c) {
                const std::vector<double> x(genes.begin() + std::ptrdiff_t(c * problem.genes),
                                            genes.begin() + std::ptrdiff_t((c + 1) * problem.genes));
                const double expected = formulas().at(std::string(benchmark.name))(x);
                EXPECT_NEAR(costs[c], expected, 2e-5 * std::max({scale, std::abs(expected), 1.0}))
                    << benchmark.name << " on " << backend->name() << ", chromosome " << c;
            }
            EXPECT_LE(costs[0], 1e-5f) << benchmark.name << " at its optimum, on " << backend->name();
            EXPECT_GE(costs[0], 0.0f) << benchmark.name;
        }
    }
}

struct Reach {
    std::string problem;
    std::uint32_t genes;
    double distance;   // to the optimum, Euclidean, that the best chromosome must be within
};

// N = 200, MI = 300, the paper's other defaults (random pairing, per-gene blending, mutation 0.05), seed 1. A
// random start is ~sqrt(G / 3) m away (sphere and Rastrigin: 9.3); Rastrigin's and Ackley's other minima are
// at least 1 away. Rosenbrock's valley defeats this GA beyond a few genes (G = 10 stalls near cost 7), so it is
// held at G = 2.
const Reach kReaches[] = {{"sphere", 10, 0.05}, {"rastrigin", 10, 0.1}, {"rosenbrock", 2, 0.2}, {"ackley", 10, 0.5}};

double distance(const std::vector<float>& genes, float optimum) {
    double squares = 0;
    for (float g : genes) squares += (double(g) - optimum) * (double(g) - optimum);
    return std::sqrt(squares);
}

TEST(Problems, TheGaReachesEveryOptimumAndTheBackendsAgree) {
    pe::ga::Config config;
    config.population = 200;
    config.max_generations = 300;
    config.acceptable_cost = 0;
    for (const Reach& reach : kReaches) {
        const pe::ga::Problem problem = pe::ga::benchmark_problem(reach.problem, reach.genes);
        std::vector<pe::ga::Result> results;
        auto backends = both_backends();
        const pe::Backend& vulkan = *backends[1];
        for (auto& backend : backends) {
            results.push_back(pe::ga::run(*backend, problem, config));
            const pe::ga::TrialResult& trial = results.back().trials.at(0);
            ASSERT_EQ(trial.best_genes.size(), reach.genes);
            EXPECT_LT(distance(trial.best_genes, pe::ga::benchmark(reach.problem).optimum), reach.distance)
                << reach.problem << " on " << backend->name() << ": cost " << trial.cost;
            EXPECT_EQ(trial.cost_curve.size(), config.max_generations + 1u);
        }
        const std::string run = std::string(reach.problem) + " G" + std::to_string(reach.genes);
        pe::test::expect_ga_runs_agree(vulkan, run, results[0], results[1]);
    }
}

TEST(Problems, ImpossibleProblemsAreRefusedByName) {
    EXPECT_THROW(pe::ga::benchmark("griewank"), pe::InputError);
    try {
        pe::ga::benchmark("griewank");
    } catch (const pe::InputError& error) {
        EXPECT_NE(std::string(error.what()).find("rastrigin"), std::string::npos) << error.what();
    }
    EXPECT_THROW(pe::ga::benchmark_problem("rosenbrock", 1), pe::InputError);
    auto cpu = pe::make_cpu_backend(1);
    pe::ga::Config config;
    config.max_generations = 2;
    pe::ga::Problem problem = pe::ga::benchmark_problem("sphere", 4);
    problem.gene_range = 0;
    EXPECT_THROW(pe::ga::run(*cpu, problem, config), pe::InputError);
    problem = pe::ga::benchmark_problem("sphere", 4);
    problem.data = {1.0f, NAN};
    EXPECT_THROW(pe::ga::run(*cpu, problem, config), pe::InputError);
    problem.data.clear();
    problem.kernels = nullptr;
    EXPECT_THROW(pe::ga::run(*cpu, problem, config), pe::InputError);
    config.follow_motion_error = true;
    EXPECT_THROW(pe::ga::run(*cpu, pe::ga::benchmark_problem("sphere", 4), config), pe::InputError);
}

// walk.h reads its T base values, then one original per gene (PROBLEM_DATA(T + i)): T + G values, 1 + G for a
// ga::Problem (T = 1). A shorter row is refused naming both lengths; the benchmarks read none, so any row passes.
TEST(Problems, ARowShorterThanTheKernelReadsIsRefused) {
    pe::ga::Problem problem{&pe::problems::walk(), 6, 1.0f, std::vector<float>(6, 0.5f)};
    try {
        problem.validate();
        ADD_FAILURE() << "a row of 6 for a kernel reading 7 passed";
    } catch (const pe::InputError& error) {
        const std::string message = error.what();
        EXPECT_NE(message.find("of 7 values"), std::string::npos) << message;
        EXPECT_NE(message.find("given 6"), std::string::npos) << message;
    }
    problem.data.push_back(0.5f);
    EXPECT_NO_THROW(problem.validate());
    for (const pe::ga::Benchmark& benchmark : pe::ga::benchmarks()) {
        EXPECT_EQ(benchmark.kernels().data_length(5, 1), 0u) << benchmark.name;
        EXPECT_NO_THROW(pe::ga::benchmark_problem(benchmark.name, 5).validate()) << benchmark.name;
    }
}

// `popengine ga --problem rastrigin` prints the same table rows and writes the same results on both backends.
TEST(Problems, TheCliPrintsTheSameRastriginTableOnBothBackends) {
    pe::test::TemporaryFolder folder("problem_cli");
    std::vector<std::string> tables;
    std::vector<nlohmann::json> trials;
    for (const std::string backend : {"cpu", "vulkan"}) {
        const std::string out = (folder.path() / (backend + ".json")).string();
        const pe::test::CommandResult run = pe::test::run_cli("ga --problem rastrigin --genes 8 --mi 40 --backend " +
                                                              backend + " --out " + out);
        ASSERT_EQ(run.exit_code, 0) << run.output;
        const std::size_t header = run.output.find("pairing");
        ASSERT_NE(header, std::string::npos) << run.output;
        tables.push_back(run.output.substr(header, run.output.find("wrote") - header));
        std::ifstream in(out);
        const nlohmann::json json = nlohmann::json::parse(in);
        EXPECT_EQ(json["config"]["problem"], "rastrigin");
        EXPECT_EQ(json["config"]["acceptable_cost"], 0.0) << "a benchmark runs every generation by default";
        EXPECT_EQ(json["trials"][0]["best_genes"].size(), 8u);
        trials.push_back(json["trials"]);
    }
    EXPECT_EQ(tables[0], tables[1]);
    EXPECT_EQ(trials[0], trials[1]);
    EXPECT_NE(tables[0].find("distance"), std::string::npos) << tables[0];
}

TEST(Problems, TheCliRefusesTheWalksFlagsForABenchmark) {
    for (const std::string flags : {"--problem sphere --layout whole", "--problem ackley --bvh walk.bvh",
                                    "--genes 12", "--problem ellipsoid"}) {
        const pe::test::CommandResult run = pe::test::run_cli("ga --backend cpu --mi 2 " + flags);
        EXPECT_EQ(run.exit_code, 2) << flags << ": " << run.output;
        const std::string named = flags.find("layout") != std::string::npos ? "--layout"
                                  : flags.find("bvh") != std::string::npos  ? "--bvh"
                                  : flags.find("genes") != std::string::npos ? "--genes"
                                                                             : "--problem";
        EXPECT_NE(run.output.find(named), std::string::npos) << flags << ": " << run.output;
    }
}

}  // namespace
