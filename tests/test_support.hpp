// Small builders shared by the test suites.
#pragma once
#include <cstdint>
#include <random>
#include <vector>

#include "batch.hpp"

namespace pe::test {

// Validation messages a test provokes on purpose; any others fail the test (tests/test_main.cpp).
extern std::uint64_t expected_validation_messages;

// Targets with `rows` random rows; population p uses row p % rows.
inline Targets random_targets(std::uint32_t populations, std::uint32_t genes, std::uint32_t transforms,
                              std::uint32_t rows, std::uint32_t seed, CostKind cost = CostKind::mean_absolute) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> value(-30.0f, 30.0f);
    Targets targets;
    targets.transforms = transforms;
    targets.genes = genes;
    targets.cost = cost;
    targets.rows.resize(std::size_t(rows) * (transforms + genes));
    for (float& v : targets.rows) v = value(rng);
    for (std::uint32_t p = 0; p < populations; ++p) targets.row_of_population.push_back(p % rows);
    return targets;
}

inline std::vector<float> random_genes(const BatchShape& shape, std::uint32_t seed, float magnitude = 5.0f) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> value(-magnitude, magnitude);
    std::vector<float> genes(shape.chromosome_count() * shape.genes);
    for (float& g : genes) g = value(rng);
    return genes;
}

}  // namespace pe::test
