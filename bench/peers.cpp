#include "peers.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>

namespace pe::bench {

WholeMotionCost::WholeMotionCost(const motion::Reference& reference)
    : start_(reference.start),
      original_(reference.values),
      transforms_(reference.transforms()),
      gene_range_(reference.largest_increment()),
      learnt_(reference.start) {}

namespace {

// xoshiro256+ (Blackman and Vigna), seeded through splitmix64: one 64-bit word per random number.
class Xoshiro256Plus {
public:
    explicit Xoshiro256Plus(std::uint64_t seed) {
        for (std::uint64_t& word : state_) {
            seed += 0x9E3779B97F4A7C15ull;
            std::uint64_t z = seed;
            z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
            z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
            word = z ^ (z >> 31);
        }
    }
    std::uint64_t operator()() {
        const std::uint64_t result = state_[0] + state_[3];
        const std::uint64_t shifted = state_[1] << 17;
        state_[2] ^= state_[0];
        state_[3] ^= state_[1];
        state_[1] ^= state_[2];
        state_[0] ^= state_[3];
        state_[2] ^= shifted;
        state_[3] = (state_[3] << 45) | (state_[3] >> 19);
        return result;
    }
    // The top 24 bits (xoshiro256+'s low bits are its weak ones) as a float in [0, 1).
    float unit() { return float((*this)() >> 40) * 0x1p-24f; }
    // Lemire's multiply-shift: uniform in [0, n) up to a bias of n / 2^32.
    std::uint32_t below(std::uint32_t n) { return std::uint32_t((((*this)() >> 32) * n) >> 32); }

private:
    std::uint64_t state_[4];
};

// Both children of (father, mother), blended, mutated, written and costed gene after gene; their costs.
std::pair<float, float> breed_and_cost(const WholeMotionCost& cost, const float* father, const float* mother,
                                       float* child, float* sibling, std::uint64_t mutation_threshold,
                                       Xoshiro256Plus& rng, std::vector<float>& child_pose,
                                       std::vector<float>& sibling_pose) {
    const std::uint32_t genes = cost.genes();
    const std::uint32_t transforms = cost.transforms();
    const float m = cost.gene_range();
    const float* original = cost.original().data();
    child_pose = cost.start();
    sibling_pose = cost.start();
    float child_sum = 0.0f;
    float sibling_sum = 0.0f;
    for (std::uint32_t frame_first = 0; frame_first < genes; frame_first += transforms) {
        for (std::uint32_t t = 0; t < transforms && frame_first + t < genes; ++t) {
            const std::uint32_t g = frame_first + t;
            const float b = rng.unit();
            float first = b * father[g] + (1.0f - b) * mother[g];
            float second = b * mother[g] + (1.0f - b) * father[g];
            if (rng() < mutation_threshold) first = (2.0f * rng.unit() - 1.0f) * m;
            if (rng() < mutation_threshold) second = (2.0f * rng.unit() - 1.0f) * m;
            child[g] = first;
            sibling[g] = second;
            child_pose[t] += first;
            sibling_pose[t] += second;
            child_sum += std::abs(child_pose[t] - original[g]);
            sibling_sum += std::abs(sibling_pose[t] - original[g]);
        }
    }
    return {child_sum / float(genes), sibling_sum / float(genes)};
}

}  // namespace

PeerRun fast_ga_loop(const WholeMotionCost& cost, std::uint32_t population, std::uint32_t generations,
                     double mutation_rate, std::uint32_t seed) {
    const std::uint32_t genes = cost.genes();
    const float m = cost.gene_range();
    Xoshiro256Plus rng(seed);
    std::vector<float> chromosomes(std::size_t(population) * genes);
    for (float& g : chromosomes) g = (2.0f * rng.unit() - 1.0f) * m;
    std::vector<float> costs(population);
    for (std::uint32_t c = 0; c < population; ++c) costs[c] = cost(chromosomes.data() + std::size_t(c) * genes);

    const std::uint32_t kept = population / 2;
    const std::uint64_t mutation_threshold =
        mutation_rate >= 1.0 ? ~std::uint64_t(0) : std::uint64_t(std::ldexp(mutation_rate, 64));
    std::vector<float> spare_sibling(genes), child_pose, sibling_pose;
    std::vector<std::uint32_t> order(population);
    auto row = [&](std::uint32_t c) { return chromosomes.data() + std::size_t(c) * genes; };
    PeerRun run;
    const auto started = std::chrono::steady_clock::now();
    for (std::uint32_t generation = 0; generation < generations; ++generation) {
        std::iota(order.begin(), order.end(), 0u);
        std::nth_element(order.begin(), order.begin() + kept, order.end(),
                         [&](std::uint32_t a, std::uint32_t b) { return costs[a] < costs[b]; });
        for (std::uint32_t slot = kept; slot < population; slot += 2) {
            const std::uint32_t father = order[rng.below(kept)];
            std::uint32_t mother = order[rng.below(kept)];
            while (mother == father) mother = order[rng.below(kept)];
            const bool has_sibling = slot + 1 < population;
            float* sibling = has_sibling ? row(order[slot + 1]) : spare_sibling.data();
            const auto [first_cost, second_cost] = breed_and_cost(cost, row(father), row(mother), row(order[slot]),
                                                                  sibling, mutation_threshold, rng, child_pose,
                                                                  sibling_pose);
            costs[order[slot]] = first_cost;
            run.evaluations += 1;
            if (has_sibling) {
                costs[order[slot + 1]] = second_cost;
                run.evaluations += 1;
            }
        }
    }
    run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    run.best_cost = *std::min_element(costs.begin(), costs.end());
    return run;
}

PeerRun naive_ga_loop(const WholeMotionCost& cost, std::uint32_t population, std::uint32_t generations,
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
