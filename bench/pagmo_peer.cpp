// pagmo2's sga on popengine's whole-motion cost; built only with POPENGINE_BENCH_PAGMO.
#include <chrono>
#include <memory>

#include <pagmo/algorithm.hpp>
#include <pagmo/algorithms/sga.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>

#include "peers.hpp"

namespace pe::bench {
namespace {

// pagmo copies its problems, so the cost is shared, not copied.
struct WalkProblem {
    std::shared_ptr<const WholeMotionCost> cost;
    pagmo::vector_double fitness(const pagmo::vector_double& x) const { return {double((*cost)(x.data()))}; }
    std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const {
        return {pagmo::vector_double(cost->genes(), -cost->gene_range()),
                pagmo::vector_double(cost->genes(), cost->gene_range())};
    }
};

}  // namespace

bool pagmo_available() { return true; }

PeerRun pagmo_sga(const WholeMotionCost& cost, std::uint32_t population, std::uint32_t generations,
                  double mutation_rate, std::uint32_t seed) {
    pagmo::problem problem{WalkProblem{std::make_shared<const WholeMotionCost>(cost)}};
    pagmo::population individuals{problem, population, seed};
    const pagmo::algorithm algorithm{pagmo::sga(generations, 1.0, 1.0, mutation_rate, 1.0, population / 2, "sbx",
                                                "uniform", "truncated", seed)};
    const unsigned long long before = individuals.get_problem().get_fevals();
    const auto started = std::chrono::steady_clock::now();
    individuals = algorithm.evolve(individuals);
    PeerRun run;
    run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    run.evaluations = individuals.get_problem().get_fevals() - before;
    run.best_cost = float(individuals.champion_f()[0]);
    return run;
}

}  // namespace pe::bench
