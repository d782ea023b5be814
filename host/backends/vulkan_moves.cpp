// Chromosomes moved on the device (ga_migrate.comp gathers and scatters them through the migrants buffer), and
// the chromosomes the host reads and writes: in place where the genes are host-visible, else through a gather.
#include <algorithm>
#include <cstring>

#include "vulkan_backend.hpp"
#include "../errors.hpp"

namespace pe {

void VulkanBackend::migrate(Batch& batch, std::span<const Migration> migrations) {
    const TimedOp timed(ops_, Op::migrate);
    check_migrations(batch, migrations);
    VulkanBatch& vb = as_vulkan(batch);
    prepare_migrants(vb, std::uint32_t(migrations.size()));
    std::vector<std::pair<std::uint64_t, std::uint32_t>> gathers, scatters;
    for (std::uint32_t i = 0; i < migrations.size(); ++i) {
        gathers.push_back({batch.layout().slot(migrations[i].from_population, migrations[i].from_chromosome), i});
        scatters.push_back({batch.layout().slot(migrations[i].to_population, migrations[i].to_chromosome), i});
    }
    write_moves(vb, 0, gathers);
    write_moves(vb, 1, scatters);
    if (!vb.migrate_sequence) vb.migrate_sequence = record_moves(vb, true);
    vb.migrate_sequence->run();
}

void VulkanBackend::write_chromosomes(Batch& batch, std::span<const std::pair<std::uint32_t, std::uint32_t>> which,
                                      std::span<const float> genes, std::span<const float> costs) {
    const TimedOp timed(ops_, Op::migrate);
    check_written_chromosomes(batch, which, genes, costs);
    VulkanBatch& vb = as_vulkan(batch);
    prepare_migrants(vb, std::uint32_t(which.size()));
    const std::uint32_t g_count = batch.shape().genes;
    std::vector<float> staged;
    std::vector<std::pair<std::uint64_t, std::uint32_t>> scatters;
    for (std::uint32_t i = 0; i < which.size(); ++i) {
        staged.insert(staged.end(), genes.begin() + std::ptrdiff_t(i) * g_count, genes.begin() + std::ptrdiff_t(i + 1) * g_count);
        staged.push_back(costs[i]);
        scatters.push_back({batch.layout().slot(which[i].first, which[i].second), i});
    }
    context_.upload(vb.migrants, 0, staged.data(), staged.size() * 4);
    write_moves(vb, 0, {});
    write_moves(vb, 1, scatters);
    if (!vb.scatter_sequence) vb.scatter_sequence = record_moves(vb, false);
    vb.scatter_sequence->run();
}

std::vector<float> VulkanBackend::read_chromosomes(const Batch& batch,
                                                   std::span<const std::pair<std::uint32_t, std::uint32_t>> which) {
    const TimedOp timed(ops_, Op::transfer);
    for (auto [p, c] : which) check_chromosome(batch, p, c);
    const VulkanBatch& vb = as_vulkan(batch);
    if (which.empty()) return {};
    if (vb.gene_segments.front().mapped()) return read_mapped_chromosomes(vb, which);
    // Made non-const by create_batch; the gather changes only the migrant buffers, which hold nothing between
    // calls.
    return gather_chromosomes(const_cast<VulkanBatch&>(vb), which);
}

// Host-visible genes (lavapipe, unified memory): read in place.
std::vector<float> VulkanBackend::read_mapped_chromosomes(const VulkanBatch& batch,
                                                          std::span<const std::pair<std::uint32_t, std::uint32_t>> which) const {
    const TileLayout& layout = batch.layout();
    std::vector<std::uint64_t> first_tile_of_segment;
    std::uint64_t first = 0;
    for (std::uint64_t tiles : batch.plan.segment_tiles) {
        first_tile_of_segment.push_back(first);
        first += tiles;
    }
    for (const vk::Buffer& segment : batch.gene_segments) segment.invalidate();
    std::vector<float> genes;
    genes.reserve(which.size() * layout.genes);
    for (auto [p, c] : which) {
        const std::uint64_t tile = std::uint64_t(p) * layout.tiles_per_population + c / layout.tile_width;
        const auto segment = std::size_t(std::upper_bound(first_tile_of_segment.begin(), first_tile_of_segment.end(), tile) -
                                         first_tile_of_segment.begin() - 1);
        const float* base = static_cast<const float*>(batch.gene_segments[segment].mapped());
        const std::uint64_t offset = first_tile_of_segment[segment] * layout.tile_floats();
        for (std::uint32_t g = 0; g < layout.genes; ++g) genes.push_back(base[layout.gene(p, c, g) - offset]);
    }
    return genes;
}

// Device-only genes: ga_migrate gathers the chromosomes into the migrants buffer (nothing is scattered), and
// only those (genes + 1) x 4 bytes each cross to the host.
std::vector<float> VulkanBackend::gather_chromosomes(VulkanBatch& batch, std::span<const std::pair<std::uint32_t, std::uint32_t>> which) {
    prepare_migrants(batch, std::uint32_t(which.size()));
    std::vector<std::pair<std::uint64_t, std::uint32_t>> gathers;
    for (std::uint32_t i = 0; i < which.size(); ++i) gathers.push_back({batch.layout().slot(which[i].first, which[i].second), i});
    write_moves(batch, 0, gathers);
    write_moves(batch, 1, {});
    if (!batch.migrate_sequence) batch.migrate_sequence = record_moves(batch, true);
    batch.migrate_sequence->run();
    batch.migrants.invalidate();
    const std::uint32_t g_count = batch.shape().genes;
    const auto* migrants = static_cast<const float*>(batch.migrants.mapped());
    std::vector<float> genes;
    genes.reserve(which.size() * g_count);
    for (std::size_t i = 0; i < which.size(); ++i) {
        genes.insert(genes.end(), migrants + i * (g_count + 1), migrants + i * (g_count + 1) + g_count);
    }
    return genes;
}

// Buffers for `count` migrants, made (and the recordings that bind them dropped) when more are needed.
void VulkanBackend::prepare_migrants(VulkanBatch& batch, std::uint32_t count) {
    if (!batch.moves_offset.empty() && count <= batch.migrant_capacity) return;
    batch.migrant_capacity = std::max<std::uint32_t>({count, 64u, batch.migrant_capacity * 2});
    batch.migrants = vk::Buffer(context_, std::uint64_t(batch.migrant_capacity) * (batch.shape().genes + 1) * 4,
                                vk::MemoryUse::upload);
    std::uint64_t pairs = 0;
    batch.moves_offset.clear();
    for (const TileChunk& chunk : batch.plan.chunks) {
        batch.moves_offset.push_back(pairs);
        const std::uint64_t region = std::min<std::uint64_t>(std::uint64_t(chunk.tiles) * batch.layout().tile_width,
                                                             batch.migrant_capacity);
        pairs += 2 * (round_up(region * 8, batch.slack.alignment) / 8);
    }
    batch.moves = vk::Buffer(context_, pairs * 8, vk::MemoryUse::upload);
    batch.move_dispatch = vk::Buffer(context_, 2 * batch.move_dispatch_stride() * batch.plan.chunks.size(), vk::MemoryUse::upload);
    batch.migrate_sequence.reset();
    batch.scatter_sequence.reset();
}

std::uint64_t VulkanBackend::region_pairs(const VulkanBatch& batch, std::size_t chunk) const {
    const std::uint64_t end = chunk + 1 < batch.moves_offset.size() ? batch.moves_offset[chunk + 1] : batch.moves.size() / 8;
    return (end - batch.moves_offset[chunk]) / 2;
}

// Writes the (global slot, migrant) pairs of one direction (0 gather, 1 scatter) into their chunks' regions,
// as slots relative to the chunk, and each chunk's count.
void VulkanBackend::write_moves(VulkanBatch& batch, int direction, std::vector<std::pair<std::uint64_t, std::uint32_t>> moves) {
    std::sort(moves.begin(), moves.end());
    auto* pairs = static_cast<std::uint32_t*>(batch.moves.mapped());
    auto* dispatch = static_cast<std::uint8_t*>(batch.move_dispatch.mapped());
    const std::uint64_t width = batch.layout().tile_width;
    std::size_t next = 0;
    for (std::size_t k = 0; k < batch.plan.chunks.size(); ++k) {
        const TileChunk& chunk = batch.plan.chunks[k];
        const std::uint64_t first_slot = chunk.first_tile * width;
        const std::uint64_t end_slot = (chunk.first_tile + chunk.tiles) * width;
        std::uint32_t count = 0;
        std::uint32_t* region = pairs + 2 * (batch.moves_offset[k] + std::uint64_t(direction) * region_pairs(batch, k));
        for (; next < moves.size() && moves[next].first < end_slot; ++next, ++count) {
            region[2 * count] = std::uint32_t(moves[next].first - first_slot);
            region[2 * count + 1] = moves[next].second;
        }
        const shaders::GaMigrateDispatch counts{{shaders::workgroups_for(count), 1, 1}, count};
        std::memcpy(dispatch + (2 * k + std::size_t(direction)) * batch.move_dispatch_stride(), &counts, sizeof(counts));
    }
    batch.moves.flush();
    batch.move_dispatch.flush();
}

// Gathers from every chunk (when `gather`), then, after a barrier, scatters into every chunk.
std::unique_ptr<vk::Sequence> VulkanBackend::record_moves(const VulkanBatch& batch, bool gather) {
    const TileLayout& layout = batch.layout();
    auto sequence = std::make_unique<vk::Sequence>(context_);
    for (int direction = gather ? 0 : 1; direction < 2; ++direction) {
        const vk::Pipeline& pipeline =
            context_.pipeline(shaders::ga_migrate, {layout.tile_width, layout.genes, std::uint32_t(direction)});
        for (std::size_t k = 0; k < batch.plan.chunks.size(); ++k) {
            const TileChunk& chunk = batch.plan.chunks[k];
            const std::uint64_t pairs = region_pairs(batch, k);
            const std::uint64_t dispatch_offset = (2 * k + std::size_t(direction)) * batch.move_dispatch_stride();
            const vk::BufferRange bindings[] = {
                batch.genes_of(chunk),
                batch.slots_of(batch.costs, chunk),
                {&batch.migrants},
                {&batch.moves, (batch.moves_offset[k] + std::uint64_t(direction) * pairs) * 8, pairs * 8},
                {&batch.move_dispatch, dispatch_offset, sizeof(shaders::GaMigrateDispatch)}};
            sequence->dispatch_indirect(pipeline, bindings, nullptr, batch.move_dispatch, dispatch_offset);
        }
        sequence->barrier();
    }
    return sequence;
}

}  // namespace pe
