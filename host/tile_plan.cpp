#include "tile_plan.hpp"

#include <algorithm>
#include <numeric>
#include <string>

#include "errors.hpp"

namespace pe {

TilePlan plan_tiles(std::uint64_t tile_count, const std::vector<std::uint64_t>& tile_bytes,
                    const DeviceLimitsForTiles& limits, std::uint64_t group_tiles) {
    const std::uint64_t largest_tile = *std::max_element(tile_bytes.begin(), tile_bytes.end());
    // A chunk starts on a multiple of `quantum` tiles so that its offset is aligned in every buffer.
    std::uint64_t quantum = 1;
    for (std::uint64_t bytes : tile_bytes) {
        std::uint64_t needed = limits.offset_alignment / std::gcd(bytes, limits.offset_alignment);
        quantum = std::lcm(quantum, needed);
    }
    const std::uint64_t buffer_tiles = limits.max_buffer_bytes / largest_tile;
    std::uint64_t chunk_tiles = std::min<std::uint64_t>(
        {limits.max_binding_bytes / largest_tile, limits.max_groups, buffer_tiles});
    const std::uint64_t group_step = std::lcm(quantum, group_tiles);
    const bool whole_groups_per_chunk = group_step <= chunk_tiles;
    if (chunk_tiles >= quantum) chunk_tiles -= chunk_tiles % (whole_groups_per_chunk ? group_step : quantum);
    if (chunk_tiles == 0 || buffer_tiles == 0 || (chunk_tiles < quantum && tile_count > chunk_tiles)) {
        throw ResourceError("device limits: one tile of " + std::to_string(largest_tile) +
                            " bytes does not fit a storage binding of " + std::to_string(limits.max_binding_bytes) +
                            " bytes; use fewer genes per chromosome");
    }
    // A buffer holds whole groups where one fits, so that work reaching across a group (mating, through the
    // buffer's address) finds all of it there; it holds whole chunks where a group fits a chunk too, else its
    // last chunk may be short.
    const bool whole_groups = group_step <= buffer_tiles;
    const std::uint64_t segment_step = whole_groups && !whole_groups_per_chunk ? group_step : chunk_tiles;
    const std::uint64_t segment_tiles = std::max(segment_step, buffer_tiles - buffer_tiles % segment_step);

    TilePlan plan;
    plan.whole_groups = whole_groups;
    for (std::uint64_t start = 0; start < tile_count; start += segment_tiles) {
        const std::uint64_t held = std::min(segment_tiles, tile_count - start);
        const auto segment = static_cast<std::uint32_t>(plan.segment_tiles.size());
        plan.segment_tiles.push_back(held);
        for (std::uint64_t offset = 0; offset < held; offset += chunk_tiles) {
            plan.chunks.push_back({segment, start + offset, offset,
                                   static_cast<std::uint32_t>(std::min(chunk_tiles, held - offset))});
        }
    }
    return plan;
}

}  // namespace pe
