// How a batch's tiles are split over device buffers and dispatches so that no binding exceeds
// maxStorageBufferRange, no buffer exceeds the allocation limit, no dispatch exceeds maxComputeWorkGroupCount,
// and every binding offset is aligned. A 10^6 x 150 batch (600 MB) on lavapipe (128 MiB bindings) becomes
// several chunks of one or more buffers.
#pragma once
#include <cstdint>
#include <vector>

namespace pe {

struct DeviceLimitsForTiles {
    std::uint64_t max_binding_bytes = 0;     // maxStorageBufferRange
    std::uint64_t max_buffer_bytes = 0;      // maxMemoryAllocationSize
    std::uint64_t offset_alignment = 1;      // minStorageBufferOffsetAlignment
    std::uint32_t max_groups = 0;            // maxComputeWorkGroupCount[0]
};

struct TileChunk {
    std::uint32_t segment = 0;            // which buffer
    std::uint64_t first_tile = 0;         // global tile index of the chunk's first tile
    std::uint64_t first_tile_in_segment = 0;
    std::uint32_t tiles = 0;              // one workgroup each
};

struct TilePlan {
    std::vector<std::uint64_t> segment_tiles;   // tiles held by each buffer
    std::vector<TileChunk> chunks;
    // Every buffer starts and ends on a group (population) boundary; chunks do too where a group fits one.
    bool whole_groups = false;
};

// tile_bytes: the bytes of one tile of every buffer split this way (genes, and per-chromosome values).
// group_tiles: tiles per population; buffers keep populations whole where one fits an allocation, so that work
// reaching across a population (mating) finds all of it in one buffer, and chunks do where one fits a binding.
// Throws ResourceError when even one tile does not fit a binding.
TilePlan plan_tiles(std::uint64_t tile_count, const std::vector<std::uint64_t>& tile_bytes,
                    const DeviceLimitsForTiles& limits, std::uint64_t group_tiles = 1);

}  // namespace pe
