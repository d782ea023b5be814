// The CPU backend's lane kernels are built once per problem and instruction set (host/backends/cpu_ga_lanes.hpp);
// every build this machine can run must give the same children and costs, bit for bit, as the one the backend
// picks, which the conformance table holds to the Vulkan backend.
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "backends/cpu_ga_lanes.hpp"

namespace {

using pe::cpu_lanes::LaneKernels;

struct Family {
    std::vector<float> genes;
    std::vector<float> costs;
};

const pe::ProblemKernels* const kProblems[] = {&pe::problems::walk(), &pe::problems::sphere(),
                                               &pe::problems::rastrigin(), &pe::problems::rosenbrock(),
                                               &pe::problems::ackley()};

// 40 chromosomes of 150 genes; 14 pairs (two groups, the second partial), one pair writing only its second child.
// The walk reads its 6 transforms' base pose and originals from the row, the benchmarks nothing.
Family breed_with(const LaneKernels& kernels, bool walk, std::uint32_t mating, float blend_rate) {
    const std::uint32_t chromosomes = 64, genes = 150, transforms = walk ? 6 : 1;
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> value(-3.0f, 3.0f);
    Family family;
    family.genes.resize(std::size_t(chromosomes) * genes);
    for (float& g : family.genes) g = value(rng);
    std::vector<float> row(transforms + genes);
    for (float& r : row) r = 10.0f * value(rng);
    const std::vector<float> ranges = {3.0f, 0.5f, 3.0f, 7.0f, 3.0f, 1.0f};
    const pe::cpu_lanes::PopulationView view{family.genes.data(), row.data(), ranges.data(), genes, transforms, 0,
                                             pe::mutation_threshold(0.1)};
    const pe::cpu_lanes::PopulationDraws draws{mating, blend_rate, 5, 99, 4};
    std::vector<pe::BredPair> pairs;
    for (std::uint32_t k = 0; k < 20; ++k) pairs.push_back({0, 24 + 2 * k, 25 + 2 * k, k % 24, (7 * k + 3) % 24, k, k != 3, true});
    family.costs.resize(2 * pairs.size());
    for (std::uint32_t first = 0; first < pairs.size(); first += pe::cpu_lanes::kCpuLanes) {
        const auto count = std::min<std::uint32_t>(pe::cpu_lanes::kCpuLanes, std::uint32_t(pairs.size()) - first);
        kernels.breed_pairs(view, draws, pairs.data() + first, count, family.costs.data() + 2 * first);
    }
    return family;
}

// ProblemKernels::lanes holds the AVX-512, AVX2 and x86-64 builds, in that order (null where
// POPENGINE_HOST_LANES_ONLY did not build one).
std::vector<const LaneKernels*> runnable_builds(const pe::ProblemKernels& problem) {
    std::vector<const LaneKernels*> builds{problem.lanes[2]};
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx2")) builds.push_back(problem.lanes[1]);
    if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq") &&
        __builtin_cpu_supports("avx512vl")) {
        builds.push_back(problem.lanes[0]);
    }
    std::erase(builds, nullptr);
    return builds;
}

TEST(CpuLanes, EveryInstructionSetBuildBreedsAlike) {
    for (const pe::ProblemKernels* problem : kProblems) {
        const bool walk = problem == &pe::problems::walk();
        for (const auto& [mating, blend_rate] : {std::pair{0u, -1.0f}, {1u, -1.0f}, {2u, 0.25f}, {2u, -1.0f}}) {
            const Family expected = breed_with(pe::cpu_lanes::lanes_for(*problem), walk, mating, blend_rate);
            for (const LaneKernels* build : runnable_builds(*problem)) {
                SCOPED_TRACE(testing::Message() << problem->name << ", " << build->instruction_set << ", mating " << mating);
                const Family actual = breed_with(*build, walk, mating, blend_rate);
                EXPECT_EQ(std::memcmp(expected.genes.data(), actual.genes.data(), expected.genes.size() * sizeof(float)), 0);
                EXPECT_EQ(std::memcmp(expected.costs.data(), actual.costs.data(), expected.costs.size() * sizeof(float)), 0);
            }
        }
    }
}

TEST(CpuLanes, TheBuildChosenIsTheWidestTheCpuRuns) {
    for (const pe::ProblemKernels* problem : kProblems) {
        EXPECT_STREQ(pe::cpu_lanes::lanes_for(*problem).instruction_set, runnable_builds(*problem).back()->instruction_set);
    }
}

}  // namespace
