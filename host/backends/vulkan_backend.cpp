// The Vulkan backend's batches: their buffers, costs and initial population, and what the backend says of its
// device (vulkan_backend.hpp has the whole of it).
#include "vulkan_backend.hpp"

#include <algorithm>
#include <bit>
#include <cstdlib>
#include <cstring>
#include <sstream>

#include "ql_learners.hpp"
#include "../errors.hpp"

namespace pe {
namespace {

// Test seam: POPENGINE_CAP_BINDING_BYTES, POPENGINE_CAP_ALLOCATION_BYTES and POPENGINE_CAP_WORKGROUPS lower the
// device's limits as the tile plan sees them, so that small batches take the chunked, several-buffer paths of
// large ones.
std::uint64_t capped(const char* variable, std::uint64_t limit) {
    const char* value = std::getenv(variable);
    if (!value) return limit;
    return std::min<std::uint64_t>(limit, std::strtoull(value, nullptr, 10));
}

// Whether the engine breeds a generation in two halves, the host's work for one overlapping the device's for the
// other: on a GPU. On a CPU device the "device" is the host's own cores, so there is no idle device time to
// hide and a second submission a generation only adds a round trip through the queue (measured on lavapipe:
// bench/results/README.md, History). POPENGINE_VULKAN_OVERLAP=1 or 0 decides instead (the tests run the
// halves on lavapipe; benchmarks compare both).
bool overlaps_host_and_device(const vk::DeviceInfo& info) {
    const char* value = std::getenv("POPENGINE_VULKAN_OVERLAP");
    if (!value || !*value) return info.type != VK_PHYSICAL_DEVICE_TYPE_CPU;
    if (std::strcmp(value, "0") != 0 && std::strcmp(value, "1") != 0) {
        throw InputError(std::string("POPENGINE_VULKAN_OVERLAP is '") + value +
                         "'; expected 1 (two halves) or 0 (one submission)");
    }
    return std::strcmp(value, "1") == 0;
}

// A buffer is indexed by 32-bit float indices in the shaders: at most 16 GiB.
constexpr std::uint64_t kLargestIndexedBuffer = std::uint64_t(1) << 34;

DeviceLimitsForTiles tile_limits(const vk::DeviceInfo& info) {
    return {capped("POPENGINE_CAP_BINDING_BYTES", info.max_storage_buffer_range),
            capped("POPENGINE_CAP_ALLOCATION_BYTES", std::min(info.max_allocation_bytes, kLargestIndexedBuffer)),
            info.min_storage_buffer_offset_alignment,
            std::uint32_t(capped("POPENGINE_CAP_WORKGROUPS", info.max_workgroup_count_x))};
}

// A breed reads random parents gene after gene. On a device whose invocations are SIMD lanes of CPU cores
// (lavapipe), chromosome-major rows (tile width 1) put 16 of a parent's genes in each cache line, a tile W wide
// only 16 / W (measured: bench/results/README.md, History). On a GPU,
// tiles as wide as a subgroup let a subgroup's reads of one gene coalesce.
std::uint32_t tile_width_for(const BatchShape& shape, const vk::DeviceInfo& info) {
    if (info.type == VK_PHYSICAL_DEVICE_TYPE_CPU) return 1;
    return std::min(std::clamp<std::uint32_t>(info.subgroup_size, 8, 64), TileLayout::of(shape).tile_width);
}

// Pairs to a breed workgroup. On a CPU device (lavapipe runs a workgroup on one thread, 8 lanes at a time) small
// workgroups spread a small generation, such as the paper's single run's 160 pairs, over the cores; a large
// one is no slower in them (measured: bench/results/README.md, History). On a GPU, 64 invocations fill two
// warps or one wavefront.
std::uint32_t breed_workgroup_for(const vk::DeviceInfo& info) {
    return info.type == VK_PHYSICAL_DEVICE_TYPE_CPU ? 16 : 64;
}

}  // namespace

VulkanBatch::VulkanBatch(vk::Context& context, const BatchShape& shape, Targets targets_in)
    : Batch(shape, std::move(targets_in), tile_width_for(shape, context.device_info())),
      limits(tile_limits(context.device_info())), breed_workgroup(breed_workgroup_for(context.device_info())),
      slack(record_slack(context.device_info())), plan(plan_batch_tiles(layout(), limits, slack)) {
    for (std::uint64_t tiles : plan.segment_tiles) gene_segments.emplace_back(context, tiles * gene_tile_bytes(), vk::MemoryUse::device);
    costs = vk::Buffer(context, layout().slots() * 4, vk::MemoryUse::readback);
    target_rows = vk::Buffer(context, targets().rows.size() * 4, vk::MemoryUse::upload);
    context.upload(target_rows, 0, targets().rows.data(), target_rows.size());
    row_of_population = vk::Buffer(context, targets().row_of_population.size() * 4, vk::MemoryUse::upload);
    context.upload(row_of_population, 0, targets().row_of_population.data(), row_of_population.size());
}

VulkanBackend::VulkanBackend(std::optional<std::uint32_t> device_index)
    : context_(vk::Context::Options{device_index, vk::validation_requested()}),
      ops_(op_recorder(context_)),
      overlaps_(overlaps_host_and_device(context_.device_info())) {}

BackendLimits VulkanBackend::limits() const {
    const vk::DeviceInfo& info = context_.device_info();
    return {info.max_storage_buffer_range, info.max_workgroup_count_x, info.min_storage_buffer_offset_alignment,
            info.max_allocation_bytes, info.device_local_bytes};
}

std::unique_ptr<QlSession> VulkanBackend::start_ql(const QlProblem& problem, const QlSchedule& schedule) {
    return start_ql_on_vulkan(context_, problem, schedule);
}

std::string VulkanBackend::device_description() const {
    const vk::DeviceInfo& info = context_.device_info();
    std::ostringstream out;
    out << info.name << " (" << info.type_name() << ", " << info.driver << ")";
    return out.str();
}

std::unique_ptr<Batch> VulkanBackend::make_batch(const BatchShape& shape, Targets targets) {
    shape.validate();
    const vk::DeviceInfo& info = context_.device_info();
    check_batch_fits(shape, targets, TileLayout::of(shape, tile_width_for(shape, info)), tile_limits(info), info);
    return std::make_unique<VulkanBatch>(context_, shape, std::move(targets));
}

void VulkanBackend::write_genes(Batch& batch, std::span<const float> genes) {
    const TimedOp timed(ops_, Op::transfer);
    VulkanBatch& vb = as_vulkan(batch);
    std::vector<float> tiled = to_tile_order(batch.shape(), batch.layout(), genes);
    std::uint64_t first_tile = 0;
    for (std::size_t s = 0; s < vb.gene_segments.size(); ++s) {
        context_.upload(vb.gene_segments[s], 0, tiled.data() + first_tile * batch.layout().tile_floats(),
                        vb.gene_segments[s].size());
        first_tile += vb.plan.segment_tiles[s];
    }
}

std::vector<float> VulkanBackend::read_genes(const Batch& batch) {
    const TimedOp timed(ops_, Op::transfer);
    const VulkanBatch& vb = as_vulkan(batch);
    std::vector<float> tiled(batch.layout().gene_floats());
    std::uint64_t first_tile = 0;
    for (std::size_t s = 0; s < vb.gene_segments.size(); ++s) {
        context_.download(vb.gene_segments[s], 0, tiled.data() + first_tile * batch.layout().tile_floats(),
                          vb.gene_segments[s].size());
        first_tile += vb.plan.segment_tiles[s];
    }
    return from_tile_order(batch.shape(), batch.layout(), tiled);
}

void VulkanBackend::evaluate(Batch& batch, std::span<float> costs) {
    const TimedOp timed(ops_, Op::evaluate);
    VulkanBatch& vb = as_vulkan(batch);
    batch.check_cost_span(costs);
    if (!vb.evaluate_sequence) vb.evaluate_sequence = record_evaluate(vb, {{0, batch.layout().tile_count}});
    vb.evaluate_sequence->run();
    slots_to_chromosome_major(batch.shape(), batch.layout(), mapped_costs(vb), costs);
}

// A sequence of its own each call: the named populations' tiles, consecutive populations as one run.
void VulkanBackend::evaluate_populations(Batch& batch, std::span<const std::uint32_t> populations, std::span<float> costs) {
    const TimedOp timed(ops_, Op::evaluate);
    check_populations(batch, populations, costs);
    if (populations.empty()) return;
    VulkanBatch& vb = as_vulkan(batch);
    const TileLayout& layout = batch.layout();
    std::vector<std::pair<std::uint64_t, std::uint64_t>> runs;
    for (std::uint32_t p : populations) {
        const std::uint64_t begin = std::uint64_t(p) * layout.tiles_per_population;
        if (!runs.empty() && runs.back().second == begin) runs.back().second += layout.tiles_per_population;
        else runs.push_back({begin, begin + layout.tiles_per_population});
    }
    record_evaluate(vb, runs)->run();
    slots_to_chromosome_major(layout, batch.shape().chromosomes, mapped_costs(vb), populations, costs);
}

// Row by row into the upload buffer the cost and breed shaders bind: T + G floats a row.
void VulkanBackend::set_target_rows(Batch& batch, std::span<const std::uint32_t> rows, std::span<const float> values) {
    const TimedOp timed(ops_, Op::transfer);
    VulkanBatch& vb = as_vulkan(batch);
    batch.replace_target_rows(rows, values);
    const std::uint64_t stride = batch.targets().row_stride();
    for (std::uint32_t row : rows) {
        context_.upload(vb.target_rows, row * stride * 4, batch.targets().rows.data() + row * stride, stride * 4);
    }
}

void VulkanBackend::set_ga_parameters(Batch& batch, const GaParameters& parameters) {
    check_ga_parameters(batch, parameters);
    VulkanBatch& vb = as_vulkan(batch);
    check_population_fits_buffer(vb);
    vb.ga = parameters;
    std::vector<std::uint32_t> settings;
    for (const PopulationGaSettings& s : parameters.populations) {
        settings.insert(settings.end(), {kernel_mating(s.mating), std::bit_cast<std::uint32_t>(s.blend_rate),
                                         s.gene_range_table, s.mutation_threshold, s.random_stream, 0, 0, 0});
    }
    vb.ga_settings = upload_buffer(settings.data(), settings.size() * 4);
    vb.gene_ranges = upload_buffer(parameters.gene_ranges.data(), parameters.gene_ranges.size() * 4);
    vb.chosen = vk::Buffer(context_, batch.layout().slots() * 4, vk::MemoryUse::upload);

    vb.children = PairRecords(context_, vb.plan, batch.layout(), vb.slack, vb.limits.max_buffer_bytes);
    vb.dispatch_stride = round_up(sizeof(shaders::GaBreedDispatch), vb.slack.alignment);
    for (VulkanBatch::BreedHalf& half : vb.breed_halves) {
        half.dispatch = vk::Buffer(context_, vb.dispatch_stride * vb.plan.chunks.size(), vk::MemoryUse::upload);
        half.sequence.reset();
    }
    vb.score_sequences.clear();
    vb.write_sequence.reset();
}

void VulkanBackend::score_initial_candidates(Batch& batch, std::uint32_t round, std::span<float> costs) {
    const TimedOp timed(ops_, Op::init);
    VulkanBatch& vb = ga_batch(batch);
    batch.check_cost_span(costs);
    check_candidate_round(batch, round);
    auto& sequence = vb.score_sequences[round];
    if (!sequence) sequence = record_initial(vb, round, false);
    sequence->run();
    slots_to_chromosome_major(batch.shape(), batch.layout(), mapped_costs(vb), costs);
}

void VulkanBackend::write_initial_population(Batch& batch, std::span<const std::uint32_t> chosen, std::span<float> costs) {
    const TimedOp timed(ops_, Op::init);
    VulkanBatch& vb = ga_batch(batch);
    batch.check_cost_span(costs);
    if (chosen.size() != batch.shape().chromosome_count()) throw InputError("initial population: one choice per slot needed");
    auto* slots = static_cast<std::uint32_t*>(vb.chosen.mapped());
    const std::uint32_t n = batch.shape().chromosomes;
    for (std::uint32_t p = 0; p < batch.shape().populations; ++p)
        for (std::uint32_t c = 0; c < n; ++c) slots[batch.layout().slot(p, c)] = chosen[std::size_t(p) * n + c];
    vb.chosen.flush();
    if (!vb.write_sequence) vb.write_sequence = record_initial(vb, 0, true);
    vb.write_sequence->run();
    slots_to_chromosome_major(batch.shape(), batch.layout(), mapped_costs(vb), costs);
}

std::vector<std::uint32_t> VulkanBackend::philox_blocks(std::uint64_t seed, std::array<std::uint32_t, 4> first,
                                                        std::uint32_t blocks) {
    if (blocks == 0) return {};
    vk::Buffer words(context_, std::uint64_t(blocks) * 16, vk::MemoryUse::readback);
    const shaders::PhiloxPush push{std::uint32_t(seed), std::uint32_t(seed >> 32), first[0], first[1], first[2],
                                   first[3], blocks};
    const vk::BufferRange bindings[] = {{&words}};
    vk::Sequence sequence(context_);
    sequence.dispatch(context_.pipeline(shaders::philox_fill, {}), bindings, &push, shaders::workgroups_for(blocks));
    sequence.run();
    words.invalidate();
    const auto* mapped = static_cast<const std::uint32_t*>(words.mapped());
    return {mapped, mapped + std::size_t(blocks) * 4};
}

VulkanBatch& VulkanBackend::as_vulkan(Batch& batch) const {
    batch.check_no_breed_in_flight("vulkan backend");
    return own<VulkanBatch>(batch);
}

const VulkanBatch& VulkanBackend::as_vulkan(const Batch& batch) const {
    batch.check_no_breed_in_flight("vulkan backend");
    return own<VulkanBatch>(batch);
}

// Ops on device time where the queue has timestamps; else on the host timer, which the clock's name says.
OpRecorder VulkanBackend::op_recorder(const vk::Context& context) {
    if (!context.device_info().timestamps) return {"host timer (the compute queue family has no timestamps)", {}};
    return {"device timestamps", [&context] { return context.device_seconds(); }};
}

// The batch's problem's shaders, made once per problem: the context keys its pipelines by shader address, so
// they live as long as the backend.
const shaders::ProblemShaders& VulkanBackend::shaders_of(const VulkanBatch& batch) {
    const ProblemKernels* problem = batch.targets().problem;
    auto found = problem_shaders_.find(problem);
    if (found == problem_shaders_.end()) found = problem_shaders_.try_emplace(problem, *problem).first;
    return found->second;
}

// Mating reads across a whole population, so one population must fit one buffer (the breed reaches it through
// the buffer's address): refused when the GA is set up, before any work.
void VulkanBackend::check_population_fits_buffer(const VulkanBatch& batch) const {
    if (batch.plan.whole_groups) return;
    throw ResourceError("vulkan backend: one population of " + std::to_string(batch.shape().chromosomes) + " x " +
                        std::to_string(batch.shape().genes) + " genes exceeds the device's largest buffer of " +
                        std::to_string(batch.limits.max_buffer_bytes) +
                        " bytes, and mating reads across a whole population; use smaller populations or "
                        "--backend cpu");
}

VulkanBatch& VulkanBackend::ga_batch(Batch& batch) const {
    VulkanBatch& vb = as_vulkan(batch);
    check_ga_parameters(batch, vb.ga);
    return vb;
}

// After a run that wrote the costs.
std::span<const float> VulkanBackend::mapped_costs(const VulkanBatch& batch) {
    batch.costs.invalidate();
    return {static_cast<const float*>(batch.costs.mapped()), batch.layout().slots()};
}

vk::Buffer VulkanBackend::upload_buffer(const void* data, std::uint64_t bytes) {
    vk::Buffer buffer(context_, std::max<std::uint64_t>(bytes, 4), vk::MemoryUse::upload);
    context_.upload(buffer, 0, data, bytes);
    return buffer;
}

std::unique_ptr<vk::Sequence> VulkanBackend::record_initial(const VulkanBatch& batch, std::uint32_t round, bool write) {
    const TileLayout& layout = batch.layout();
    const vk::Pipeline& pipeline = context_.pipeline(
        shaders_of(batch).initial, {layout.tile_width, layout.genes, batch.targets().transforms,
                           static_cast<std::uint32_t>(batch.targets().cost), write ? 1u : 0u,
                           batch.targets().row_stride()});
    auto sequence = std::make_unique<vk::Sequence>(context_);
    for (const TileChunk& chunk : batch.plan.chunks) {
        const shaders::GaInitPush push{static_cast<std::uint32_t>(chunk.first_tile), layout.tiles_per_population,
                                       batch.shape().chromosomes, round, std::uint32_t(batch.ga.seed),
                                       std::uint32_t(batch.ga.seed >> 32), chunk.tiles};
        const vk::BufferRange bindings[] = {batch.genes_of(chunk), batch.slots_of(batch.costs, chunk),
                                            {&batch.target_rows}, {&batch.row_of_population},
                                            batch.slots_of(batch.chosen, chunk), {&batch.ga_settings},
                                            {&batch.gene_ranges}};
        sequence->dispatch(pipeline, bindings, &push, slot_workgroups(layout, chunk.tiles));
    }
    return sequence;
}

// Costs the tiles of `runs` ([begin, end) global tiles, ascending), chunk by chunk.
std::unique_ptr<vk::Sequence> VulkanBackend::record_evaluate(const VulkanBatch& batch,
                                                             const std::vector<std::pair<std::uint64_t, std::uint64_t>>& runs) {
    const TileLayout& layout = batch.layout();
    const vk::Pipeline& pipeline = context_.pipeline(
        shaders_of(batch).cost, {layout.tile_width, layout.genes, batch.targets().transforms,
                        static_cast<std::uint32_t>(batch.targets().cost), batch.targets().row_stride()});
    auto sequence = std::make_unique<vk::Sequence>(context_);
    for (const TileChunk& chunk : batch.plan.chunks) {
        const vk::BufferRange bindings[] = {batch.genes_of(chunk), batch.slots_of(batch.costs, chunk),
                                            {&batch.target_rows}, {&batch.row_of_population}};
        for (const auto& [run_begin, run_end] : runs) {
            const std::uint64_t begin = std::max(run_begin, chunk.first_tile);
            const std::uint64_t end = std::min<std::uint64_t>(run_end, chunk.first_tile + chunk.tiles);
            if (begin >= end) continue;
            const shaders::CostPush push{static_cast<std::uint32_t>(chunk.first_tile), layout.tiles_per_population,
                                         batch.shape().chromosomes, std::uint32_t(begin - chunk.first_tile),
                                         std::uint32_t(end - chunk.first_tile)};
            sequence->dispatch(pipeline, bindings, &push, slot_workgroups(layout, end - begin));
        }
    }
    return sequence;
}

// The workgroups of `tiles` tiles for the shaders that run one invocation per slot; never more than the
// tiles, which the plan keeps within maxComputeWorkGroupCount.
std::uint32_t VulkanBackend::slot_workgroups(const TileLayout& layout, std::uint64_t tiles) {
    return shaders::workgroups_for(tiles * layout.tile_width);
}

std::unique_ptr<Backend> make_vulkan_backend(std::optional<std::uint32_t> device_index) {
    return std::make_unique<VulkanBackend>(device_index);
}

}  // namespace pe
