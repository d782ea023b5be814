// Moving chromosomes between populations inside a backend (islands), and writing migrants from elsewhere.
#include <gtest/gtest.h>

#include "backend.hpp"
#include "errors.hpp"
#include "test_support.hpp"

namespace {

using pe::test::both_backends;

std::vector<float> chromosome(const std::vector<float>& genes, const pe::BatchShape& shape, std::uint32_t p, std::uint32_t c) {
    const auto first = genes.begin() + std::ptrdiff_t((std::size_t(p) * shape.chromosomes + c) * shape.genes);
    return {first, first + shape.genes};
}

TEST(Migration, EverySourceIsReadBeforeAnyDestinationIsWritten) {
    const pe::BatchShape shape{3, 10, 12};
    const std::vector<float> genes = pe::test::random_genes(shape, 17);
    for (auto& backend : both_backends()) {
        SCOPED_TRACE(backend->name());
        auto batch = backend->create_batch(shape, pe::test::random_targets(3, 12, 6, 1, 4));   // one row: islands
        backend->write_genes(*batch, genes);
        // (1, 5) is both a destination and a source: its old genes must reach (2, 0).
        const pe::Migration moves[] = {{0, 1, 1, 5}, {1, 5, 2, 0}, {2, 3, 0, 9}};
        backend->migrate(*batch, moves);
        const std::vector<float> after = backend->read_genes(*batch);
        EXPECT_EQ(chromosome(after, shape, 1, 5), chromosome(genes, shape, 0, 1));
        EXPECT_EQ(chromosome(after, shape, 2, 0), chromosome(genes, shape, 1, 5));
        EXPECT_EQ(chromosome(after, shape, 0, 9), chromosome(genes, shape, 2, 3));
        EXPECT_EQ(chromosome(after, shape, 0, 1), chromosome(genes, shape, 0, 1));   // a source stays
        std::size_t changed = 0;
        for (std::size_t i = 0; i < genes.size(); ++i) changed += after[i] != genes[i];
        EXPECT_EQ(changed, 3u * shape.genes);
    }
}

TEST(Migration, WrittenMigrantsReplaceTheirSlotsAndCostAsBefore) {
    const pe::BatchShape shape{2, 9, 6};
    for (auto& backend : both_backends()) {
        SCOPED_TRACE(backend->name());
        auto batch = backend->create_batch(shape, pe::test::random_targets(2, 6, 6, 1, 8));
        backend->write_genes(*batch, pe::test::random_genes(shape, 3));
        const std::vector<float> migrants = {1, 2, 3, 4, 5, 6, -1, -2, -3, -4, -5, -6};
        const std::pair<std::uint32_t, std::uint32_t> which[] = {{0, 8}, {1, 0}};
        const float costs[] = {0.5f, 0.25f};
        backend->write_chromosomes(*batch, which, migrants, costs);
        EXPECT_EQ(backend->read_chromosomes(*batch, which), migrants);
    }
}

TEST(Migration, RefusesDoubleWritesOutOfRangeAndDifferentTargets) {
    const pe::BatchShape shape{2, 4, 6};
    for (auto& backend : both_backends()) {
        SCOPED_TRACE(backend->name());
        auto batch = backend->create_batch(shape, pe::test::random_targets(2, 6, 6, 2, 1));   // rows differ
        const pe::Migration across[] = {{0, 0, 1, 1}};
        EXPECT_THROW(backend->migrate(*batch, across), pe::InputError);
        const pe::Migration twice[] = {{0, 0, 0, 3}, {0, 1, 0, 3}};
        EXPECT_THROW(backend->migrate(*batch, twice), pe::InputError);
        const pe::Migration outside[] = {{0, 0, 0, 4}};
        EXPECT_THROW(backend->migrate(*batch, outside), pe::InputError);
        const std::pair<std::uint32_t, std::uint32_t> which[] = {{0, 1}};
        const float too_few[] = {1, 2, 3};
        const float cost[] = {0};
        EXPECT_THROW(backend->write_chromosomes(*batch, which, too_few, cost), pe::InputError);
    }
}

}  // namespace
