// How a Vulkan batch fits its device, decided before anything is allocated: the chromosome length the device's
// shader loops allow, the tile plan of every per-gene and per-slot buffer, the bytes they take in all; and the
// breed's pair records (a region per chunk of the tile plan, packed into as many buffers as the allocation limit
// needs).
#pragma once
#include <cstdint>
#include <vector>

#include "../batch.hpp"
#include "../tile_plan.hpp"
#include "../vulkan/context.hpp"

namespace pe {

inline std::uint64_t round_up(std::uint64_t value, std::uint64_t multiple) {
    return (value + multiple - 1) / multiple * multiple;
}

// llvmpipe (lavapipe) silently ends a shader invocation's loops after 65,535 iterations in all
// (LP_MAX_TGSI_LOOP_ITERATIONS). Its code for the breed spends about three a gene: a loop inside a branch costs
// an iteration even where no lane takes it. A longer chromosome would be bred and costed over its first genes
// only, so the backend refuses it there (InputError), with room to spare below where that begins (~21,800 genes).
constexpr std::uint32_t kLlvmpipeLargestChromosome = 16384;
void check_chromosome_fits_loops(const BatchShape& shape, const vk::DeviceInfo& info);

// ga_breed.comp's pair record: two uvec4.
constexpr std::uint64_t kPairRecordBytes = 32;

// What each chunk's record region adds to a record a slot: half 1's first record starts at the next flush unit
// (write_pair_records), and the region ends on a binding offset alignment.
struct RecordSlack {
    std::uint64_t flush_unit = 0;   // bytes: a record, or nonCoherentAtomSize where that is larger
    std::uint64_t alignment = 16;   // minStorageBufferOffsetAlignment, at least 16
    std::uint64_t bytes() const { return flush_unit + alignment; }
};
RecordSlack record_slack(const vk::DeviceInfo& info);

// The tile plan of a batch: gene, cost and record tiles within every binding, allocation and workgroup limit,
// the limits lowered by the slack a record region adds.
TilePlan plan_batch_tiles(const TileLayout& layout, const DeviceLimitsForTiles& limits, const RecordSlack& slack);

// Bytes of device memory a batch takes on the Vulkan backend: batch_bytes (genes, costs, targets) plus the
// candidate choice (a word a slot) and the pair records with their regions' slack.
std::uint64_t vulkan_batch_bytes(const BatchShape& shape, const Targets& targets, const TileLayout& layout,
                                 const TilePlan& plan, const RecordSlack& slack);

// Refuses, before anything is allocated, a batch the device cannot run: chromosomes too long for llvmpipe
// (InputError), more bytes than its device memory or a cost buffer past its largest allocation (ResourceError).
void check_batch_fits(const BatchShape& shape, const Targets& targets, const TileLayout& layout,
                      const DeviceLimitsForTiles& limits, const vk::DeviceInfo& info);

// Where each chunk's record region lies: in chunk order, a new buffer where the next would pass the allocation
// limit. Each fits a binding and a buffer, the plan having sized chunks within the limits less the slack.
struct RecordRegion {
    std::size_t buffer = 0;
    std::uint64_t offset = 0, bytes = 0;
};
std::vector<RecordRegion> record_regions(const TilePlan& plan, const TileLayout& layout, const RecordSlack& slack,
                                         std::uint64_t max_buffer_bytes);

class PairRecords {
public:
    PairRecords() = default;
    PairRecords(vk::Context& context, const TilePlan& plan, const TileLayout& layout, const RecordSlack& slack,
                std::uint64_t max_buffer_bytes);

    vk::BufferRange binding(std::size_t chunk) const;
    std::uint32_t* mapped(std::size_t chunk) const;   // the chunk's region's first record
    std::uint64_t capacity(std::size_t chunk) const;  // in records
    std::uint64_t flush_unit() const { return slack_.flush_unit; }
    void flush() const;

private:
    RecordSlack slack_;
    std::vector<vk::Buffer> buffers_;
    std::vector<RecordRegion> regions_;
};

}  // namespace pe
