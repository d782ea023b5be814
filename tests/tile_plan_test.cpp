#include <gtest/gtest.h>

#include "backends/vulkan_batch_plan.hpp"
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

// The Vulkan specification's minimums, which every conformant device meets or exceeds.
const pe::DeviceLimitsForTiles kSpecMinimums{1ull << 27, 1ull << 30, 256, 65535};

// Short chromosomes (the clustered walk, G = 6: 24 bytes of genes a slot) have more bytes of pair records a slot
// (32) than of genes: the records' regions too stay within a binding and their buffers within an allocation,
// with room for half 1's start at the next flush unit; and the batch's bytes count them. learn's 110000 x 25
// runs x 25 frames, under lavapipe's limits, the specification's minimums and a GPU's.
TEST(TilePlan, PairRecordsOfShortChromosomesStayWithinEveryLimit) {
    const pe::BatchShape shape{25 * 25, 110000, 6};
    const pe::TileLayout layout = pe::TileLayout::of(shape, 1);
    const pe::Targets targets;
    // A GPU's workgroup count (2^31 - 1) bounds no chunk: there the binding does.
    const pe::DeviceLimitsForTiles gpu{1ull << 27, 1ull << 32, 64, 0x7fffffff};
    for (const pe::DeviceLimitsForTiles& limits : {kLavapipe, kSpecMinimums, gpu}) {
        const pe::RecordSlack slack{64, std::max<std::uint64_t>(16, limits.offset_alignment)};
        const pe::TilePlan plan = pe::plan_batch_tiles(layout, limits, slack);
        expect_plan_respects(plan, layout.tile_count, layout.tile_floats() * 4, 4, limits);
        const std::vector<pe::RecordRegion> regions = pe::record_regions(plan, layout, slack, limits.max_buffer_bytes);
        ASSERT_EQ(regions.size(), plan.chunks.size());
        std::vector<std::uint64_t> buffer_end;
        for (std::size_t k = 0; k < regions.size(); ++k) {
            const std::uint64_t slots = std::uint64_t(plan.chunks[k].tiles) * layout.tile_width;
            EXPECT_LE(regions[k].bytes, limits.max_binding_bytes);
            EXPECT_GE(regions[k].bytes, slots * pe::kPairRecordBytes + slack.flush_unit);
            EXPECT_EQ(regions[k].offset % slack.alignment, 0u);
            buffer_end.resize(regions[k].buffer + 1, 0);
            EXPECT_EQ(regions[k].offset, buffer_end[regions[k].buffer]) << "regions are packed in order";
            buffer_end[regions[k].buffer] = regions[k].offset + regions[k].bytes;
        }
        for (std::uint64_t end : buffer_end) EXPECT_LE(end, limits.max_buffer_bytes);
        // Genes 24 + cost 4 + candidate choice 4 + records 32 bytes a slot, and each region's slack.
        const std::uint64_t per_slot = layout.slots() * (24 + 4 + 4 + 32);
        const std::uint64_t bytes = pe::vulkan_batch_bytes(shape, targets, layout, plan, slack);
        EXPECT_GE(bytes, per_slot);
        EXPECT_LE(bytes, per_slot + plan.chunks.size() * (slack.bytes() + slack.alignment));
    }
}

}  // namespace
