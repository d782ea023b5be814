#include "vulkan_batch_plan.hpp"

#include <algorithm>

#include <string>

#include "../backend.hpp"
#include "../errors.hpp"

namespace pe {
namespace {

std::uint64_t region_bytes(const TileChunk& chunk, const TileLayout& layout, const RecordSlack& slack) {
    return round_up(std::uint64_t(chunk.tiles) * layout.tile_width * kPairRecordBytes + slack.flush_unit,
                    slack.alignment);
}

}  // namespace

void check_chromosome_fits_loops(const BatchShape& shape, const vk::DeviceInfo& info) {
    if (info.name.find("llvmpipe") == std::string::npos || shape.genes <= kLlvmpipeLargestChromosome) return;
    throw InputError("vulkan backend: chromosomes of " + std::to_string(shape.genes) + " genes are longer than llvmpipe " +
                     "runs correctly (at most " + std::to_string(kLlvmpipeLargestChromosome) +
                     " genes: it ends a shader invocation's loops after 65,535 iterations); use --backend cpu");
}

RecordSlack record_slack(const vk::DeviceInfo& info) {
    return {std::max<std::uint64_t>(kPairRecordBytes, info.non_coherent_atom_bytes),
            std::max<std::uint64_t>(16, info.min_storage_buffer_offset_alignment)};
}

TilePlan plan_batch_tiles(const TileLayout& layout, const DeviceLimitsForTiles& limits, const RecordSlack& slack) {
    DeviceLimitsForTiles lowered = limits;
    lowered.max_binding_bytes -= std::min(lowered.max_binding_bytes, slack.bytes());
    lowered.max_buffer_bytes -= std::min(lowered.max_buffer_bytes, slack.bytes());
    const std::uint64_t record_tile_bytes = std::uint64_t(layout.tile_width) * kPairRecordBytes;
    return plan_tiles(layout.tile_count,
                      {layout.tile_floats() * 4, std::uint64_t(layout.tile_width) * 4, record_tile_bytes}, lowered,
                      layout.tiles_per_population);
}

std::uint64_t vulkan_batch_bytes(const BatchShape& shape, const Targets& targets, const TileLayout& layout,
                                 const TilePlan& plan, const RecordSlack& slack) {
    std::uint64_t records = 0;
    for (const TileChunk& chunk : plan.chunks) records += region_bytes(chunk, layout, slack);
    return batch_bytes(shape, targets, layout.tile_width) + layout.slots() * 4 + records;
}

void check_batch_fits(const BatchShape& shape, const Targets& targets, const TileLayout& layout,
                      const DeviceLimitsForTiles& limits, const vk::DeviceInfo& info) {
    check_chromosome_fits_loops(shape, info);
    const RecordSlack slack = record_slack(info);
    const std::uint64_t data = batch_bytes(shape, targets, layout.tile_width);
    const std::uint64_t needed = vulkan_batch_bytes(shape, targets, layout, plan_batch_tiles(layout, limits, slack), slack);
    if (needed > info.device_local_bytes) {
        throw ResourceError("vulkan backend: a batch of " + shape.to_string() + " needs " + std::to_string(needed) +
                            " bytes (" + std::to_string(data) + " bytes of genes, costs and targets, " +
                            std::to_string(needed - data) + " of breed records and initial choices); the device '" +
                            info.name + "' has " + std::to_string(info.device_local_bytes) +
                            " bytes of device memory");
    }
    if (layout.slots() * 4 > limits.max_buffer_bytes) {
        throw ResourceError("vulkan backend: a batch of " + shape.to_string() + " needs a cost buffer of " +
                            std::to_string(layout.slots() * 4) + " bytes; the device's largest buffer is " +
                            std::to_string(limits.max_buffer_bytes) + " bytes");
    }
}

std::vector<RecordRegion> record_regions(const TilePlan& plan, const TileLayout& layout, const RecordSlack& slack,
                                         std::uint64_t max_buffer_bytes) {
    std::vector<RecordRegion> regions;
    std::uint64_t filled = 0;
    std::size_t buffer = 0;
    for (const TileChunk& chunk : plan.chunks) {
        const std::uint64_t bytes = region_bytes(chunk, layout, slack);
        if (filled > 0 && filled + bytes > max_buffer_bytes) {
            ++buffer;
            filled = 0;
        }
        regions.push_back({buffer, filled, bytes});
        filled += bytes;
    }
    return regions;
}

PairRecords::PairRecords(vk::Context& context, const TilePlan& plan, const TileLayout& layout,
                         const RecordSlack& slack, std::uint64_t max_buffer_bytes)
    : slack_(slack), regions_(record_regions(plan, layout, slack, max_buffer_bytes)) {
    std::vector<std::uint64_t> buffer_bytes(regions_.back().buffer + 1, 0);
    for (const RecordRegion& region : regions_) buffer_bytes[region.buffer] = region.offset + region.bytes;
    for (std::uint64_t bytes : buffer_bytes) buffers_.emplace_back(context, bytes, vk::MemoryUse::upload);
}

vk::BufferRange PairRecords::binding(std::size_t chunk) const {
    const RecordRegion& region = regions_[chunk];
    return {&buffers_[region.buffer], region.offset, region.bytes};
}

std::uint32_t* PairRecords::mapped(std::size_t chunk) const {
    const RecordRegion& region = regions_[chunk];
    return static_cast<std::uint32_t*>(buffers_[region.buffer].mapped()) + region.offset / 4;
}

std::uint64_t PairRecords::capacity(std::size_t chunk) const { return regions_[chunk].bytes / kPairRecordBytes; }

void PairRecords::flush() const {
    for (const vk::Buffer& buffer : buffers_) buffer.flush();
}

}  // namespace pe
