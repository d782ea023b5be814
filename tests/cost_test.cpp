// The cost kernel: hand-computed cases on both backends (tests/conformance_test.cpp holds the backends to each
// other on random batches of many shapes).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "backend.hpp"
#include "errors.hpp"
#include "test_support.hpp"

namespace {

using pe::BatchShape;
using pe::CostKind;
using pe::Targets;

using pe::test::both_backends;

std::vector<float> costs_of(pe::Backend& backend, const BatchShape& shape, const Targets& targets,
                            const std::vector<float>& genes) {
    auto batch = backend.create_batch(shape, targets);
    backend.write_genes(*batch, genes);
    std::vector<float> costs(shape.chromosome_count());
    backend.evaluate(*batch, costs);
    return costs;
}

// Whole motion, 2 frames x 2 transforms. Base (1, 0); increments (0.5, 1) then (-0.5, 2) give the learnt poses
// (1.5, 1) and (1, 3) against originals (1, 1) and (1, 2): differences 0.5, 0, 0, 1.
Targets two_frame_targets(CostKind cost) {
    Targets targets;
    targets.transforms = 2;
    targets.genes = 4;
    targets.cost = cost;
    targets.rows = {1.0f, 0.0f, /* originals */ 1.0f, 1.0f, 1.0f, 2.0f};
    targets.row_of_population = {0};
    return targets;
}

TEST(Cost, HandComputedWholeMotion) {
    const BatchShape shape{1, 2, 4};
    const std::vector<float> genes = {0.5f, 1.0f, -0.5f, 2.0f, /* a perfect chromosome */ 0.0f, 1.0f, 0.0f, 1.0f};
    for (auto& backend : both_backends()) {
        SCOPED_TRACE(backend->name());
        std::vector<float> mae = costs_of(*backend, shape, two_frame_targets(CostKind::mean_absolute), genes);
        EXPECT_FLOAT_EQ(mae[0], 0.375f);
        EXPECT_FLOAT_EQ(mae[1], 0.0f);
        std::vector<float> rmse = costs_of(*backend, shape, two_frame_targets(CostKind::root_mean_square), genes);
        EXPECT_FLOAT_EQ(rmse[0], std::sqrt(1.25f / 4.0f));
        EXPECT_FLOAT_EQ(rmse[1], 0.0f);
    }
}

// Clustered: each population is one frame; its base is the pose it starts from. Two populations, two rows.
TEST(Cost, HandComputedClustered) {
    Targets targets;
    targets.transforms = 2;
    targets.genes = 2;
    targets.rows = {0.0f, 0.0f, 1.0f, 2.0f, /* row 1 */ 1.0f, 2.0f, 4.0f, 2.0f};
    targets.row_of_population = {0, 1};
    const BatchShape shape{2, 1, 2};
    const std::vector<float> genes = {1.0f, 1.0f, /* population 1 */ 3.0f, 0.0f};
    for (auto& backend : both_backends()) {
        SCOPED_TRACE(backend->name());
        std::vector<float> costs = costs_of(*backend, shape, targets, genes);
        EXPECT_FLOAT_EQ(costs[0], 0.5f);   // pose (1, 1) vs (1, 2)
        EXPECT_FLOAT_EQ(costs[1], 0.0f);   // pose (4, 2) vs (4, 2)
    }
}

TEST(Cost, GenesRoundTripThroughBothBackends) {
    const BatchShape shape{3, 70, 12};
    const Targets targets = pe::test::random_targets(3, 12, 6, 1, 5);
    const std::vector<float> genes = pe::test::random_genes(shape, 5);
    for (auto& backend : both_backends()) {
        SCOPED_TRACE(backend->name());
        auto batch = backend->create_batch(shape, targets);
        backend->write_genes(*batch, genes);
        EXPECT_EQ(backend->read_genes(*batch), genes);
    }
}

TEST(Cost, RejectsImpossibleSizesBeforeAllocating) {
    for (auto& backend : both_backends()) {
        SCOPED_TRACE(backend->name());
        Targets targets = pe::test::random_targets(1, 6, 6, 1, 1);
        EXPECT_THROW(backend->create_batch({1, 0, 6}, targets), pe::InputError);
        EXPECT_THROW(backend->create_batch({0, 4, 6}, targets), pe::InputError);
        Targets no_genes = targets;
        no_genes.genes = 0;
        EXPECT_THROW(backend->create_batch({1, 4, 0}, no_genes), pe::InputError);
        // 10^5 populations x 10^6 chromosomes x 6 genes is 2.4 TB: refused with the bytes named.
        Targets many = pe::test::random_targets(100000, 6, 6, 1, 1);
        try {
            backend->create_batch({100000, 1000000, 6}, many);
            ADD_FAILURE() << "a 2.4 TB batch was accepted";
        } catch (const pe::ResourceError& error) {
            EXPECT_NE(std::string(error.what()).find("bytes"), std::string::npos) << error.what();
        }
    }
}

TEST(Cost, RejectsTargetsThatDoNotMatchTheBatch) {
    auto cpu = pe::make_cpu_backend(1);
    Targets targets = pe::test::random_targets(2, 6, 6, 1, 1);
    EXPECT_THROW(cpu->create_batch({3, 4, 6}, targets), pe::InputError);    // rows for 2 populations, 3 asked
    EXPECT_THROW(cpu->create_batch({2, 4, 12}, targets), pe::InputError);   // 6 genes described, 12 asked
    targets.transforms = 4;                                                  // 6 genes are not whole frames of 4
    EXPECT_THROW(cpu->create_batch({2, 4, 6}, targets), pe::InputError);
}

}  // namespace
