// The GA peers popengine is measured against, on the same problem: the whole-motion mean absolute error of one
// F x T-gene chromosome of increments against the reference (the cost kernel's `mae`, G = 150 for the bundled
// walk), genes in [-m, m] with m the reference's largest increment.
#pragma once
#include <cstdint>
#include <vector>

#include "motion/reference.hpp"

namespace pe::bench {

// The cost of a chromosome-major chromosome, summed in gene order as the cost kernel does.
class WholeMotionCost {
public:
    explicit WholeMotionCost(const motion::Reference& reference);
    std::uint32_t genes() const { return std::uint32_t(original_.size()); }
    float gene_range() const { return gene_range_; }
    std::uint32_t transforms() const { return transforms_; }
    const std::vector<float>& start() const { return start_; }
    const std::vector<float>& original() const { return original_; }
    template <typename Gene>
    float operator()(const Gene* chromosome) const {
        learnt_ = start_;
        float sum = 0.0f;
        for (std::uint32_t g = 0; g < genes(); ++g) {
            float& value = learnt_[g % transforms_];
            value += float(chromosome[g]);
            sum += value > original_[g] ? value - original_[g] : original_[g] - value;
        }
        return sum / float(genes());
    }

private:
    std::vector<float> start_;
    std::vector<float> original_;   // frame-major, as the genes
    std::uint32_t transforms_;
    float gene_range_;
    mutable std::vector<float> learnt_;
};

// A generation loop's work: `evaluations` chromosomes made and costed in `seconds` (the initial population
// excluded), and the best cost at the end.
struct PeerRun {
    std::uint64_t evaluations = 0;
    double seconds = 0;
    float best_cost = 0;
    double evaluations_per_second() const { return seconds > 0 ? double(evaluations) / seconds : 0; }
};

// popengine's algorithm as the plain single-threaded loop a careful person writes (the yardstick): truncation to
// the best half by std::nth_element, random pairs of distinct survivors, two sibling children per pair blended
// with b drawn per gene (b and 1 - b), each gene then redrawn in [-m, m] with probability `mutation_rate`, both
// children made, mutated and costed in one pass over the genes; xoshiro256+, one 64-bit draw per random number.
PeerRun fast_ga_loop(const WholeMotionCost& cost, std::uint32_t population, std::uint32_t generations,
                     double mutation_rate, std::uint32_t seed);

// The same algorithm written naively (the yardstick of the first benchmarks): std::mt19937 through
// std::uniform_real_distribution, three draws per gene pair, the whole population std::sort-ed every generation,
// each child costed in a second pass.
PeerRun naive_ga_loop(const WholeMotionCost& cost, std::uint32_t population, std::uint32_t generations,
                      double mutation_rate, std::uint32_t seed);

// pagmo2's sga with its closest operators: truncated selection of the best half, sbx crossover, uniform
// mutation of each gene with probability `mutation_rate` (pure elitism reinsertion, pagmo's only one).
// Available where the build found pagmo2 (POPENGINE_BENCH_PAGMO).
PeerRun pagmo_sga(const WholeMotionCost& cost, std::uint32_t population, std::uint32_t generations,
                  double mutation_rate, std::uint32_t seed);
bool pagmo_available();

}  // namespace pe::bench
