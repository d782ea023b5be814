// The GA kernels of kernels/ga_ops.h compiled for the CPU backend with SIMD lanes: up to kCpuLanes pairs,
// candidates or chromosomes of one population side by side, each lane computing exactly what one shader
// invocation computes.
#pragma once
#include <cstdint>

#include "../backend.hpp"
#include "../problem_kernels.hpp"

namespace pe::cpu_lanes {

inline constexpr std::uint32_t kCpuLanes = 16;

// One population's chromosomes, chromosome-major (chromosome c's gene g at genes[c * genes_per_chromosome + g]).
struct PopulationView {
    float* genes;
    const float* data_row;               // the problem's data (the walk: base pose, then originals)
    const float* gene_ranges;            // its m_t, one per transform
    std::uint32_t genes_per_chromosome;
    std::uint32_t transforms;
    std::uint32_t cost_kind;
    std::uint32_t mutation_threshold;    // mutation_threshold() of its rate
};

struct PopulationDraws {
    std::uint32_t mating;
    float blend_rate;
    std::uint32_t random_stream;
    std::uint64_t seed;
    std::uint32_t generation;
};

// The lane kernels of one problem and instruction set. The lane build is compiled once per problem and set
// (cmake/popengine_problem.cmake), and lanes_for() picks the widest the running CPU has, so one binary runs on
// either.
struct LaneKernels {
    const char* instruction_set;
    // Breeds `count` <= kCpuLanes pairs of the population; costs[2i] and costs[2i + 1] are pair i's children's.
    void (*breed_pairs)(const PopulationView& view, const PopulationDraws& draws, const BredPair* pairs,
                        std::uint32_t count, float* costs);
    // Asks the caches for the rows of `count` pairs to be bred next, parents to read and children to write: a
    // group's 64 random rows would otherwise each cost a memory latency at every cache line.
    void (*prefetch_rows)(const PopulationView& view, const BredPair* pairs, std::uint32_t count);
    // Generates and costs `count` <= kCpuLanes initial candidates, storing candidate i's genes in slots[i] if `store`.
    void (*initial_candidates)(const PopulationView& view, const PopulationDraws& draws, const std::uint32_t* candidates,
                               const std::uint32_t* slots, std::uint32_t count, bool store, float* costs);
    // The costs of `count` <= kCpuLanes consecutive chromosomes from `first`.
    void (*chromosome_costs)(const PopulationView& view, std::uint32_t first, std::uint32_t count, float* costs);
};

// The problem's build for this CPU: AVX-512 (F, BW, DQ, VL) where it has it, else AVX2, else the x86-64 baseline.
const LaneKernels& lanes_for(const ProblemKernels& problem);

}  // namespace pe::cpu_lanes
