#include <gtest/gtest.h>

#include "batch.hpp"
#include "errors.hpp"
#include "tile_plan.hpp"

namespace {

// lavapipe's limits on this project's machines (../shared/MEASURED.md).
const pe::DeviceLimitsForTiles kLavapipe{128ull << 20, 2ull << 30, 16, 65535};

void expect_plan_respects(const pe::TilePlan& plan, std::uint64_t tile_count, std::uint64_t gene_tile_bytes,
                          std::uint64_t slot_tile_bytes, const pe::DeviceLimitsForTiles& limits) {
    std::uint64_t covered = 0;
    for (const pe::TileChunk& chunk : plan.chunks) {
        EXPECT_EQ(chunk.first_tile, covered) << "chunks are contiguous and in order";
        EXPECT_LE(chunk.tiles * gene_tile_bytes, limits.max_binding_bytes);
        EXPECT_LE(chunk.tiles, limits.max_groups);
        EXPECT_EQ(chunk.first_tile_in_segment * gene_tile_bytes % limits.offset_alignment, 0u);
        EXPECT_EQ(chunk.first_tile * slot_tile_bytes % limits.offset_alignment, 0u);
        EXPECT_LE(chunk.first_tile_in_segment + chunk.tiles, plan.segment_tiles[chunk.segment]);
        covered += chunk.tiles;
    }
    EXPECT_EQ(covered, tile_count);
    for (std::uint64_t tiles : plan.segment_tiles) EXPECT_LE(tiles * gene_tile_bytes, limits.max_buffer_bytes);
}

TEST(TilePlan, MillionByHundredFiftySplitsUnderLavapipesBindingLimit) {
    const pe::TileLayout layout = pe::TileLayout::of({1, 1000000, 150});
    const std::uint64_t gene_tile = layout.tile_floats() * 4;
    const pe::TilePlan plan = pe::plan_tiles(layout.tile_count, {gene_tile, layout.tile_width * 4ull}, kLavapipe);
    EXPECT_GE(plan.chunks.size(), 5u);   // 600 MB in bindings of at most 128 MiB
    expect_plan_respects(plan, layout.tile_count, gene_tile, layout.tile_width * 4ull, kLavapipe);
}

TEST(TilePlan, ManySmallPopulationsSplitUnderTheWorkgroupCountLimit) {
    const pe::TileLayout layout = pe::TileLayout::of({10000, 800, 6});   // 130000 tiles, each one workgroup
    const std::uint64_t gene_tile = layout.tile_floats() * 4;
    const pe::TilePlan plan = pe::plan_tiles(layout.tile_count, {gene_tile, layout.tile_width * 4ull}, kLavapipe);
    EXPECT_GE(plan.chunks.size(), 2u);
    expect_plan_respects(plan, layout.tile_count, gene_tile, layout.tile_width * 4ull, kLavapipe);
}

TEST(TilePlan, SeveralBuffersWhenTheAllocationLimitIsSmall) {
    const pe::DeviceLimitsForTiles limits{1 << 20, 3 << 20, 256, 65535};
    const pe::TileLayout layout = pe::TileLayout::of({7, 1000, 150});
    const std::uint64_t gene_tile = layout.tile_floats() * 4;
    const pe::TilePlan plan = pe::plan_tiles(layout.tile_count, {gene_tile, layout.tile_width * 4ull}, limits);
    EXPECT_GE(plan.segment_tiles.size(), 2u);
    expect_plan_respects(plan, layout.tile_count, gene_tile, layout.tile_width * 4ull, limits);
}

TEST(TilePlan, OddTileSizesStillGiveAlignedOffsets) {
    const pe::DeviceLimitsForTiles limits{100000, 1 << 30, 256, 65535};
    const pe::TileLayout layout = pe::TileLayout::of({50, 9, 7});   // tile width 16, 448-byte tiles
    const std::uint64_t gene_tile = layout.tile_floats() * 4;
    const pe::TilePlan plan = pe::plan_tiles(layout.tile_count, {gene_tile, layout.tile_width * 4ull}, limits);
    expect_plan_respects(plan, layout.tile_count, gene_tile, layout.tile_width * 4ull, limits);
}

TEST(TilePlan, RefusesATileLargerThanABinding) {
    EXPECT_THROW(pe::plan_tiles(10, {1 << 20, 256}, {1 << 19, 1 << 30, 16, 65535}), pe::ResourceError);
}

TEST(TileLayout, NarrowTilesForSmallPopulations) {
    EXPECT_EQ(pe::TileLayout::of({1, 320, 150}).tile_width, 64u);
    EXPECT_EQ(pe::TileLayout::of({1, 320, 150}).tiles_per_population, 5u);
    EXPECT_EQ(pe::TileLayout::of({1, 6, 6}).tile_width, 8u);
    EXPECT_EQ(pe::TileLayout::of({1, 20, 6}).tile_width, 32u);
}

}  // namespace

namespace {

TEST(TilePlan, ChunksKeepPopulationsWholeWhenOneFitsABinding) {
    const pe::TileLayout layout = pe::TileLayout::of({9375, 320, 6});   // the paper's Table 2 as one batch
    const std::uint64_t gene_tile = layout.tile_floats() * 4;
    const pe::DeviceLimitsForTiles limits{1 << 20, 2ull << 30, 16, 1000};
    const pe::TilePlan plan =
        pe::plan_tiles(layout.tile_count, {gene_tile, layout.tile_width * 4ull}, limits, layout.tiles_per_population);
    EXPECT_TRUE(plan.whole_groups);
    EXPECT_GE(plan.chunks.size(), 2u);
    for (const pe::TileChunk& chunk : plan.chunks) {
        EXPECT_EQ(chunk.first_tile % layout.tiles_per_population, 0u);
        EXPECT_EQ(chunk.tiles % layout.tiles_per_population, 0u);
    }
    expect_plan_respects(plan, layout.tile_count, gene_tile, layout.tile_width * 4ull, limits);
}

// Each buffer starts on a population boundary, so that a population is whole in one buffer.
void expect_buffers_hold_whole_populations(const pe::TilePlan& plan, std::uint64_t tiles_per_population) {
    std::uint64_t first = 0;
    for (std::uint64_t tiles : plan.segment_tiles) {
        EXPECT_EQ(first % tiles_per_population, 0u);
        first += tiles;
    }
}

TEST(TilePlan, APopulationLargerThanABindingSpansChunksOfOneBuffer) {
    const pe::TileLayout layout = pe::TileLayout::of({2, 1000000, 150}, 8);
    const std::uint64_t gene_tile = layout.tile_floats() * 4;
    const pe::TilePlan plan = pe::plan_tiles(layout.tile_count, {gene_tile, layout.tile_width * 4ull}, kLavapipe,
                                             layout.tiles_per_population);
    EXPECT_TRUE(plan.whole_groups);
    EXPECT_EQ(plan.segment_tiles.size(), 1u);   // 1.2 GB in one buffer of at most 2 GiB
    EXPECT_GE(plan.chunks.size(), 9u);          // and in bindings of at most 128 MiB
    expect_buffers_hold_whole_populations(plan, layout.tiles_per_population);
    expect_plan_respects(plan, layout.tile_count, gene_tile, layout.tile_width * 4ull, kLavapipe);
}

TEST(TilePlan, BuffersOfSeveralPopulationsEachOverABindingStartOnPopulations) {
    const pe::DeviceLimitsForTiles limits{1 << 16, 1 << 20, 16, 65535};
    const pe::TileLayout layout = pe::TileLayout::of({20, 500, 150}, 8);   // 63 tiles of 4800 bytes a population
    const std::uint64_t gene_tile = layout.tile_floats() * 4;
    const pe::TilePlan plan =
        pe::plan_tiles(layout.tile_count, {gene_tile, layout.tile_width * 4ull}, limits, layout.tiles_per_population);
    EXPECT_TRUE(plan.whole_groups);
    EXPECT_EQ(plan.segment_tiles.front(), 3u * layout.tiles_per_population);   // three populations fit 1 MiB
    expect_buffers_hold_whole_populations(plan, layout.tiles_per_population);
    expect_plan_respects(plan, layout.tile_count, gene_tile, layout.tile_width * 4ull, limits);
}

TEST(TilePlan, APopulationLargerThanABufferIsSaidSo) {
    const pe::DeviceLimitsForTiles limits{1 << 20, 3 << 20, 16, 65535};
    const pe::TileLayout layout = pe::TileLayout::of({2, 10000, 150}, 8);   // 6 MB a population
    const std::uint64_t gene_tile = layout.tile_floats() * 4;
    const pe::TilePlan plan =
        pe::plan_tiles(layout.tile_count, {gene_tile, layout.tile_width * 4ull}, limits, layout.tiles_per_population);
    EXPECT_FALSE(plan.whole_groups);
    expect_plan_respects(plan, layout.tile_count, gene_tile, layout.tile_width * 4ull, limits);
}

}  // namespace
