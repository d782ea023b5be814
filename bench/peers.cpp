#include "peers.hpp"

#include <algorithm>
#include <chrono>
#include <numeric>
#include <random>

namespace pe::bench {

WholeMotionCost::WholeMotionCost(const motion::Reference& reference)
    : start_(reference.start),
      original_(reference.values),
      transforms_(reference.transforms()),
      gene_range_(reference.largest_increment()),
      learnt_(reference.start) {}

PeerRun plain_ga_loop(const WholeMotionCost& cost, std::uint32_t population, std::uint32_t generations,
                      double mutation_rate, std::uint32_t seed) {
    const std::uint32_t genes = cost.genes();
    const float m = cost.gene_range();
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    std::uniform_real_distribution<float> gene_value(-m, m);

    std::vector<float> chromosomes(std::size_t(population) * genes);
    for (float& g : chromosomes) g = gene_value(rng);
    std::vector<float> costs(population);
    for (std::uint32_t c = 0; c < population; ++c) costs[c] = cost(chromosomes.data() + std::size_t(c) * genes);

    const std::uint32_t kept = population / 2;
    std::uniform_int_distribution<std::uint32_t> survivor(0, kept - 1);
    std::vector<std::uint32_t> order(population);
    PeerRun run;
    const auto started = std::chrono::steady_clock::now();
    for (std::uint32_t generation = 0; generation < generations; ++generation) {
        std::iota(order.begin(), order.end(), 0u);
        std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return costs[a] < costs[b]; });
        for (std::uint32_t slot = kept; slot < population; slot += 2) {
            const std::uint32_t father = order[survivor(rng)];
            std::uint32_t mother = order[survivor(rng)];
            while (mother == father) mother = order[survivor(rng)];
            const float* f = chromosomes.data() + std::size_t(father) * genes;
            const float* mo = chromosomes.data() + std::size_t(mother) * genes;
            const bool has_sibling = slot + 1 < population;
            float* child = chromosomes.data() + std::size_t(order[slot]) * genes;
            float* sibling = has_sibling ? chromosomes.data() + std::size_t(order[slot + 1]) * genes : nullptr;
            for (std::uint32_t g = 0; g < genes; ++g) {
                const float b = unit(rng);
                child[g] = unit(rng) < mutation_rate ? gene_value(rng) : b * f[g] + (1.0f - b) * mo[g];
                if (has_sibling) sibling[g] = unit(rng) < mutation_rate ? gene_value(rng) : b * mo[g] + (1.0f - b) * f[g];
            }
            costs[order[slot]] = cost(child);
            run.evaluations += 1;
            if (has_sibling) {
                costs[order[slot + 1]] = cost(sibling);
                run.evaluations += 1;
            }
        }
    }
    run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    run.best_cost = *std::min_element(costs.begin(), costs.end());
    return run;
}

#ifndef POPENGINE_BENCH_PAGMO
bool pagmo_available() { return false; }
PeerRun pagmo_sga(const WholeMotionCost&, std::uint32_t, std::uint32_t, double, std::uint32_t) { return {}; }
#endif

}  // namespace pe::bench
