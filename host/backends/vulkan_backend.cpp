// The Vulkan backend: genes live in device buffers for the life of a batch, split into chunks that respect the
// device's binding, allocation and workgroup-count limits; work is recorded once per batch and resubmitted.
#include <sstream>

#include "backend.hpp"
#include "backends/shaders.hpp"
#include "errors.hpp"
#include "thread_pool.hpp"
#include "tile_plan.hpp"
#include "vulkan/context.hpp"

namespace pe {
namespace {

class VulkanBatch final : public Batch {
public:
    VulkanBatch(vk::Context& context, const BatchShape& shape, Targets targets_in)
        : Batch(shape, std::move(targets_in)) {
        const vk::DeviceInfo& info = context.device_info();
        plan = plan_tiles(layout().tile_count, {gene_tile_bytes(), slot_tile_bytes()},
                          {info.max_storage_buffer_range, info.max_allocation_bytes,
                           info.min_storage_buffer_offset_alignment, info.max_workgroup_count_x});
        for (std::uint64_t tiles : plan.segment_tiles) gene_segments.emplace_back(context, tiles * gene_tile_bytes(), vk::MemoryUse::device);
        costs = vk::Buffer(context, layout().slots() * 4, vk::MemoryUse::readback);
        target_rows = vk::Buffer(context, targets().rows.size() * 4, vk::MemoryUse::upload);
        context.upload(target_rows, 0, targets().rows.data(), target_rows.size());
        row_of_population = vk::Buffer(context, targets().row_of_population.size() * 4, vk::MemoryUse::upload);
        context.upload(row_of_population, 0, targets().row_of_population.data(), row_of_population.size());
    }

    std::uint64_t gene_tile_bytes() const { return layout().tile_floats() * 4; }
    std::uint64_t slot_tile_bytes() const { return std::uint64_t(layout().tile_width) * 4; }

    vk::BufferRange genes_of(const TileChunk& chunk) const {
        return {&gene_segments[chunk.segment], chunk.first_tile_in_segment * gene_tile_bytes(),
                chunk.tiles * gene_tile_bytes()};
    }
    vk::BufferRange slots_of(const vk::Buffer& buffer, const TileChunk& chunk) const {
        return {&buffer, chunk.first_tile * slot_tile_bytes(), chunk.tiles * slot_tile_bytes()};
    }

    TilePlan plan;
    std::vector<vk::Buffer> gene_segments;
    vk::Buffer costs;
    vk::Buffer target_rows;
    vk::Buffer row_of_population;
    std::unique_ptr<vk::Sequence> evaluate_sequence;
};

class VulkanBackend final : public Backend {
public:
    explicit VulkanBackend(std::optional<std::uint32_t> device_index)
        : context_(vk::Context::Options{device_index, vk::validation_requested()}) {}

    std::string name() const override { return "vulkan"; }
    ThreadPool& threads() override { return host_threads_; }
    vk::Context* vulkan_context() override { return &context_; }
    std::string device_description() const override {
        const vk::DeviceInfo& info = context_.device_info();
        std::ostringstream out;
        out << info.name << " (" << info.type_name() << ", " << info.driver << ")";
        return out.str();
    }

    std::unique_ptr<Batch> create_batch(const BatchShape& shape, Targets targets) override {
        shape.validate();
        const std::uint64_t needed = batch_bytes(shape, targets);
        const std::uint64_t limit = context_.device_info().device_local_bytes;
        if (needed > limit) {
            throw ResourceError("vulkan backend: a batch of " + shape.to_string() + " needs " + std::to_string(needed) +
                                " bytes; the device '" + context_.device_info().name + "' has " +
                                std::to_string(limit) + " bytes of device memory");
        }
        return std::make_unique<VulkanBatch>(context_, shape, std::move(targets));
    }

    void write_genes(Batch& batch, std::span<const float> genes) override {
        VulkanBatch& vb = as_vulkan(batch);
        std::vector<float> tiled = to_tile_order(batch.shape(), genes);
        std::uint64_t first_tile = 0;
        for (std::size_t s = 0; s < vb.gene_segments.size(); ++s) {
            context_.upload(vb.gene_segments[s], 0, tiled.data() + first_tile * batch.layout().tile_floats(),
                            vb.gene_segments[s].size());
            first_tile += vb.plan.segment_tiles[s];
        }
    }

    std::vector<float> read_genes(const Batch& batch) override {
        const VulkanBatch& vb = static_cast<const VulkanBatch&>(batch);
        std::vector<float> tiled(batch.layout().gene_floats());
        std::uint64_t first_tile = 0;
        for (std::size_t s = 0; s < vb.gene_segments.size(); ++s) {
            context_.download(vb.gene_segments[s], 0, tiled.data() + first_tile * batch.layout().tile_floats(),
                              vb.gene_segments[s].size());
            first_tile += vb.plan.segment_tiles[s];
        }
        return from_tile_order(batch.shape(), tiled);
    }

    void evaluate(Batch& batch, std::span<float> costs) override {
        VulkanBatch& vb = as_vulkan(batch);
        batch.check_cost_span(costs);
        if (!vb.evaluate_sequence) vb.evaluate_sequence = record_evaluate(vb);
        vb.evaluate_sequence->run();
        slots_to_chromosome_major(batch.shape(),
                                  {static_cast<const float*>(vb.costs.mapped()), batch.layout().slots()}, costs);
    }

    std::vector<std::uint32_t> philox_blocks(std::uint64_t seed, std::array<std::uint32_t, 4> first,
                                             std::uint32_t blocks) override {
        if (blocks == 0) return {};
        vk::Buffer words(context_, std::uint64_t(blocks) * 16, vk::MemoryUse::readback);
        const shaders::PhiloxPush push{std::uint32_t(seed), std::uint32_t(seed >> 32), first[0], first[1], first[2],
                                       first[3], blocks};
        const vk::BufferRange bindings[] = {{&words}};
        vk::Sequence sequence(context_);
        sequence.dispatch(context_.pipeline(shaders::philox_fill, {}), bindings, &push, (blocks + 63) / 64);
        sequence.run();
        const auto* mapped = static_cast<const std::uint32_t*>(words.mapped());
        return {mapped, mapped + std::size_t(blocks) * 4};
    }

private:
    static VulkanBatch& as_vulkan(Batch& batch) { return static_cast<VulkanBatch&>(batch); }

    std::unique_ptr<vk::Sequence> record_evaluate(const VulkanBatch& batch) {
        const TileLayout& layout = batch.layout();
        const vk::Pipeline& pipeline = context_.pipeline(
            shaders::cost, {layout.tile_width, layout.genes, batch.targets().transforms,
                            static_cast<std::uint32_t>(batch.targets().cost)});
        auto sequence = std::make_unique<vk::Sequence>(context_);
        for (const TileChunk& chunk : batch.plan.chunks) {
            const shaders::CostPush push{static_cast<std::uint32_t>(chunk.first_tile), layout.tiles_per_population,
                                         batch.shape().chromosomes};
            const vk::BufferRange bindings[] = {batch.genes_of(chunk), batch.slots_of(batch.costs, chunk),
                                                {&batch.target_rows}, {&batch.row_of_population}};
            sequence->dispatch(pipeline, bindings, &push, chunk.tiles);
        }
        return sequence;
    }

    vk::Context context_;
    ThreadPool host_threads_;
};

}  // namespace

std::unique_ptr<Backend> make_vulkan_backend(std::optional<std::uint32_t> device_index) {
    return std::make_unique<VulkanBackend>(device_index);
}

}  // namespace pe
