// A generation's breed on the device: each half's pair records written into the chunks' regions, its recorded
// dispatches submitted, and its children's costs read once it is done.
#include <algorithm>
#include <cstring>

#include "vulkan_backend.hpp"
#include "../errors.hpp"

namespace pe {

void VulkanBackend::submit_breed(Batch& batch, std::uint32_t half_index, std::uint32_t generation,
                                 std::span<const ChildRecord> children, std::span<float> child_costs) {
    const TimedOp timed(ops_, Op::breed);
    auto& vb = own<VulkanBatch>(batch);
    check_ga_parameters(batch, vb.ga);
    check_population_fits_buffer(vb);
    VulkanBatch::BreedHalf& half = vb.breed_halves[half_index];
    write_pair_records(vb, pair_siblings(children), generation, half_index);
    if (!half.sequence) half.sequence = record_breed(vb, half);
    half.child_slots.clear();
    for (const ChildRecord& child : children) {
        half.child_slots.push_back(batch.layout().slot(child.population, child.chromosome));
    }
    half.child_costs = child_costs;
    half.sequence->submit();
}

void VulkanBackend::complete_breed(Batch& batch, std::uint32_t half_index) {
    const TimedOp timed(ops_, Op::breed, TimedOp::Count::continuation);
    auto& vb = own<VulkanBatch>(batch);
    VulkanBatch::BreedHalf& half = vb.breed_halves[half_index];
    half.sequence->wait();
    const float* costs = mapped_costs(vb).data();
    for (std::size_t i = 0; i < half.child_slots.size(); ++i) half.child_costs[i] = costs[half.child_slots[i]];
}

// Each pair goes to the chunk that holds its first child (a chunk has a record for each of its slots), its
// slots relative to the segment (buffer) that holds its population; then each chunk's dispatch counts.
// Half 1's records follow half 0's in each chunk's region, from the next flush unit (the host never writes
// into a unit the device may be reading); distinct first children make both fit its record a slot, and
// children named twice, which would not, are refused.
void VulkanBackend::write_pair_records(VulkanBatch& batch, const std::vector<BredPair>& pairs, std::uint32_t generation,
                                       std::uint32_t half_index) {
    const TileLayout& layout = batch.layout();
    const std::vector<TileChunk>& chunks = batch.plan.chunks;
    VulkanBatch::BreedHalf& half = batch.breed_halves[half_index];
    std::vector<std::uint32_t> first(chunks.size(), 0);
    for (std::size_t k = 0; half_index == 1 && k < chunks.size(); ++k) {
        const std::uint64_t end = batch.children.binding(k).offset +
                                  std::uint64_t(batch.breed_halves[0].pair_counts[k]) * kPairRecordBytes;
        first[k] = std::uint32_t((round_up(end, batch.children.flush_unit()) - batch.children.binding(k).offset) /
                                 kPairRecordBytes);
    }
    std::vector<std::uint32_t>& counts = half.pair_counts;
    counts.assign(chunks.size(), 0);
    for (const BredPair& pair : pairs) {
        const std::uint64_t tile = layout.slot(pair.population, pair.first_child) / layout.tile_width;
        const auto k = std::size_t(std::upper_bound(chunks.begin(), chunks.end(), tile,
                                                    [](std::uint64_t t, const TileChunk& c) { return t < c.first_tile; }) -
                                   chunks.begin() - 1);
        const std::uint64_t segment_slot = (chunks[k].first_tile - chunks[k].first_tile_in_segment) * layout.tile_width;
        auto slot = [&](std::uint32_t c) { return std::uint32_t(layout.slot(pair.population, c) - segment_slot); };
        if (first[k] + counts[k] >= batch.children.capacity(k)) {
            throw InputError("breed: more pairs than slots in a chunk (a child named twice?)");
        }
        std::uint32_t* record = batch.children.mapped(k) + std::uint64_t(first[k] + counts[k]++) * kPairRecordBytes / 4;
        record[0] = slot(pair.first_child);
        record[1] = slot(pair.second_child);
        record[2] = slot(pair.father);
        record[3] = slot(pair.mother);
        record[4] = pair.index;
        record[5] = (pair.write_first ? 1u : 0u) | (pair.write_second ? 2u : 0u);
        record[6] = record[7] = 0;
    }
    auto* dispatch = static_cast<std::uint8_t*>(half.dispatch.mapped());
    for (std::size_t k = 0; k < chunks.size(); ++k) {
        const shaders::GaBreedDispatch dispatch_counts{
            {(counts[k] + batch.breed_workgroup - 1) / batch.breed_workgroup, 1, 1}, counts[k],
            generation, first[k]};
        std::memcpy(dispatch + k * batch.dispatch_stride, &dispatch_counts, sizeof(dispatch_counts));
    }
    batch.children.flush();
    half.dispatch.flush();
}

std::unique_ptr<vk::Sequence> VulkanBackend::record_breed(const VulkanBatch& batch, const VulkanBatch::BreedHalf& half) {
    const TileLayout& layout = batch.layout();
    const vk::Pipeline& pipeline = context_.pipeline(
        shaders_of(batch).breed, {layout.tile_width, layout.genes, batch.targets().transforms,
                            static_cast<std::uint32_t>(batch.targets().cost), batch.targets().row_stride(),
                            batch.breed_workgroup});
    auto sequence = std::make_unique<vk::Sequence>(context_);
    for (std::size_t k = 0; k < batch.plan.chunks.size(); ++k) {
        const TileChunk& chunk = batch.plan.chunks[k];
        const std::uint64_t segment_tile = chunk.first_tile - chunk.first_tile_in_segment;
        const shaders::GaBreedPush push{
            shaders::address_words(batch.gene_segments[chunk.segment].device_address()),
            shaders::address_words(batch.costs.device_address() + segment_tile * batch.slot_tile_bytes()),
            static_cast<std::uint32_t>(segment_tile), layout.tiles_per_population, std::uint32_t(batch.ga.seed),
            std::uint32_t(batch.ga.seed >> 32)};
        const vk::BufferRange bindings[] = {
            {&batch.target_rows},
            {&batch.row_of_population},
            batch.children.binding(k),
            {&batch.ga_settings},
            {&half.dispatch, k * batch.dispatch_stride, sizeof(shaders::GaBreedDispatch)},
            {&batch.gene_ranges}};
        sequence->dispatch_indirect(pipeline, bindings, &push, half.dispatch, k * batch.dispatch_stride);
    }
    return sequence;
}

}  // namespace pe
