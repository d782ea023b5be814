// The Vulkan backend: genes live in device buffers for the life of a batch, split into chunks that respect the
// device's binding, allocation and workgroup-count limits; work is recorded once per batch and resubmitted.
#include <algorithm>
#include <bit>
#include <cstdlib>
#include <cstring>
#include <map>
#include <sstream>

#include "backend.hpp"
#include "backends/op_recorder.hpp"
#include "backends/ql_learners.hpp"
#include "backends/shaders.hpp"
#include "backends/vulkan_batch_plan.hpp"
#include "errors.hpp"
#include "thread_pool.hpp"
#include "tile_plan.hpp"
#include "vulkan/context.hpp"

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

class VulkanBatch final : public Batch {
public:
    VulkanBatch(vk::Context& context, const BatchShape& shape, Targets targets_in)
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

    std::uint64_t gene_tile_bytes() const { return layout().tile_floats() * 4; }
    std::uint64_t slot_tile_bytes() const { return std::uint64_t(layout().tile_width) * 4; }

    vk::BufferRange genes_of(const TileChunk& chunk) const {
        return {&gene_segments[chunk.segment], chunk.first_tile_in_segment * gene_tile_bytes(),
                chunk.tiles * gene_tile_bytes()};
    }
    vk::BufferRange slots_of(const vk::Buffer& buffer, const TileChunk& chunk) const {
        return {&buffer, chunk.first_tile * slot_tile_bytes(), chunk.tiles * slot_tile_bytes()};
    }

    DeviceLimitsForTiles limits;   // as the plan saw them
    std::uint32_t breed_workgroup;
    RecordSlack slack;
    TilePlan plan;
    std::vector<vk::Buffer> gene_segments;
    vk::Buffer costs;
    vk::Buffer target_rows;
    vk::Buffer row_of_population;
    std::unique_ptr<vk::Sequence> evaluate_sequence;

    // The GA's, made by set_ga_parameters.
    GaParameters ga;
    vk::Buffer ga_settings;
    vk::Buffer mutation_skips;
    vk::Buffer gene_ranges;
    vk::Buffer chosen;                          // write_initial_population's candidate per slot
    PairRecords children;                       // a region per chunk
    std::uint64_t dispatch_stride = 0;
    std::map<std::uint32_t, std::unique_ptr<vk::Sequence>> score_sequences;   // by round
    std::unique_ptr<vk::Sequence> write_sequence;

    // Each half of a breed (Backend::start_breed) has its own dispatch counts and submission; both share
    // `children`, half 1's records in each chunk's region following half 0's.
    struct BreedHalf {
        vk::Buffer dispatch;                      // a GaBreedDispatch per chunk, `dispatch_stride` apart
        std::unique_ptr<vk::Sequence> sequence;
        std::vector<std::uint32_t> pair_counts;   // per chunk, as submitted
        std::vector<std::uint64_t> child_slots;   // where the submitted children's costs land
        std::span<float> child_costs;             // and where they go
    };
    std::array<BreedHalf, 2> breed_halves;

    // Islands: migrants pass through `migrants` (genes then cost each); `moves` holds per chunk a gather region
    // and a scatter region of (slot, migrant) pairs, each for as many as the chunk's slots or the migrants,
    // whichever is fewer; `move_dispatch` their counts.
    std::uint32_t migrant_capacity = 0;
    vk::Buffer migrants;
    vk::Buffer moves;
    vk::Buffer move_dispatch;
    std::vector<std::uint64_t> moves_offset;   // per chunk: first pair of its gather region; scatter follows
    std::unique_ptr<vk::Sequence> migrate_sequence;
    std::unique_ptr<vk::Sequence> scatter_sequence;
};

std::uint64_t round_up(std::uint64_t value, std::uint64_t multiple) { return (value + multiple - 1) / multiple * multiple; }

class VulkanBackend final : public Backend {
public:
    explicit VulkanBackend(std::optional<std::uint32_t> device_index)
        : context_(vk::Context::Options{device_index, vk::validation_requested()}) {}

    std::string name() const override { return "vulkan"; }
    ThreadPool& threads() override { return host_threads_; }
    BackendLimits limits() const override {
        const vk::DeviceInfo& info = context_.device_info();
        return {info.max_storage_buffer_range, info.max_workgroup_count_x, info.min_storage_buffer_offset_alignment,
                info.max_allocation_bytes, info.device_local_bytes};
    }
    OpTimes op_times() const override { return ops_.times(); }
    std::unique_ptr<QlSession> start_ql(const QlProblem& problem, const QlSchedule& schedule) override {
        return start_ql_on_vulkan(context_, problem, schedule);
    }
    std::string device_description() const override {
        const vk::DeviceInfo& info = context_.device_info();
        std::ostringstream out;
        out << info.name << " (" << info.type_name() << ", " << info.driver << ")";
        return out.str();
    }

    std::unique_ptr<Batch> make_batch(const BatchShape& shape, Targets targets) override {
        shape.validate();
        const vk::DeviceInfo& info = context_.device_info();
        check_batch_fits(shape, targets, TileLayout::of(shape, tile_width_for(shape, info)), tile_limits(info), info);
        return std::make_unique<VulkanBatch>(context_, shape, std::move(targets));
    }

    void write_genes(Batch& batch, std::span<const float> genes) override {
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

    std::vector<float> read_genes(const Batch& batch) override {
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

    void evaluate(Batch& batch, std::span<float> costs) override {
        const TimedOp timed(ops_, Op::evaluate);
        VulkanBatch& vb = as_vulkan(batch);
        batch.check_cost_span(costs);
        if (!vb.evaluate_sequence) vb.evaluate_sequence = record_evaluate(vb, {{0, batch.layout().tile_count}});
        vb.evaluate_sequence->run();
        slots_to_chromosome_major(batch.shape(), batch.layout(), mapped_costs(vb), costs);
    }

    // A sequence of its own each call: the named populations' tiles, consecutive populations as one run.
    void evaluate_populations(Batch& batch, std::span<const std::uint32_t> populations, std::span<float> costs) override {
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
    void set_target_rows(Batch& batch, std::span<const std::uint32_t> rows, std::span<const float> values) override {
        const TimedOp timed(ops_, Op::transfer);
        VulkanBatch& vb = as_vulkan(batch);
        batch.replace_target_rows(rows, values);
        const std::uint64_t stride = batch.targets().row_stride();
        for (std::uint32_t row : rows) {
            context_.upload(vb.target_rows, row * stride * 4, batch.targets().rows.data() + row * stride, stride * 4);
        }
    }

    void set_ga_parameters(Batch& batch, const GaParameters& parameters) override {
        check_ga_parameters(batch, parameters);
        VulkanBatch& vb = as_vulkan(batch);
        check_population_fits_buffer(vb);
        vb.ga = parameters;
        std::vector<std::uint32_t> settings;
        for (const PopulationGaSettings& s : parameters.populations) {
            settings.insert(settings.end(), {s.mating, std::bit_cast<std::uint32_t>(s.blend_rate),
                                             s.gene_range_table, s.mutation_table,
                                             s.random_stream,
                                             std::bit_cast<std::uint32_t>(
                                                 mutation_skip_scale(parameters.mutation_skips[s.mutation_table])),
                                             0, 0});
        }
        vb.ga_settings = upload_buffer(settings.data(), settings.size() * 4);
        vb.mutation_skips = upload_buffer(parameters.mutation_skips.data(), parameters.mutation_skips.size() * 4);
        vb.gene_ranges = upload_buffer(parameters.gene_ranges.data(), parameters.gene_ranges.size() * 4);
        vb.chosen = vk::Buffer(context_, batch.layout().slots() * 4, vk::MemoryUse::upload);

        const std::uint64_t alignment = std::max<std::uint64_t>(16, context_.device_info().min_storage_buffer_offset_alignment);
        vb.children = PairRecords(context_, vb.plan, batch.layout(), vb.slack, vb.limits.max_buffer_bytes);
        vb.dispatch_stride = round_up(sizeof(shaders::GaBreedDispatch), alignment);
        for (VulkanBatch::BreedHalf& half : vb.breed_halves) {
            half.dispatch = vk::Buffer(context_, vb.dispatch_stride * vb.plan.chunks.size(), vk::MemoryUse::upload);
            half.sequence.reset();
        }
        vb.score_sequences.clear();
        vb.write_sequence.reset();
    }

    void score_initial_candidates(Batch& batch, std::uint32_t round, std::span<float> costs) override {
        const TimedOp timed(ops_, Op::init);
        VulkanBatch& vb = ga_batch(batch);
        batch.check_cost_span(costs);
        check_candidate_round(batch, round);
        auto& sequence = vb.score_sequences[round];
        if (!sequence) sequence = record_initial(vb, round, false);
        sequence->run();
        slots_to_chromosome_major(batch.shape(), batch.layout(), mapped_costs(vb), costs);
    }

    void write_initial_population(Batch& batch, std::span<const std::uint32_t> chosen, std::span<float> costs) override {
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

    bool breeds_apart_from_host() const override { return overlaps_; }

    void submit_breed(Batch& batch, std::uint32_t half_index, std::uint32_t generation,
                      std::span<const ChildRecord> children, std::span<float> child_costs) override {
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

    void complete_breed(Batch& batch, std::uint32_t half_index) override {
        const TimedOp timed(ops_, Op::breed, TimedOp::Count::continuation);
        auto& vb = own<VulkanBatch>(batch);
        VulkanBatch::BreedHalf& half = vb.breed_halves[half_index];
        half.sequence->wait();
        const float* costs = mapped_costs(vb).data();
        for (std::size_t i = 0; i < half.child_slots.size(); ++i) half.child_costs[i] = costs[half.child_slots[i]];
    }

    void migrate(Batch& batch, std::span<const Migration> migrations) override {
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

    void write_chromosomes(Batch& batch, std::span<const std::pair<std::uint32_t, std::uint32_t>> which,
                           std::span<const float> genes, std::span<const float> costs) override {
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

    std::vector<float> read_chromosomes(const Batch& batch,
                                        std::span<const std::pair<std::uint32_t, std::uint32_t>> which) override {
        const TimedOp timed(ops_, Op::transfer);
        for (auto [p, c] : which) check_chromosome(batch, p, c);
        const VulkanBatch& vb = as_vulkan(batch);
        if (which.empty()) return {};
        if (vb.gene_segments.front().mapped()) return read_mapped_chromosomes(vb, which);
        // Made non-const by create_batch; the gather changes only the migrant buffers, which hold nothing between
        // calls.
        return gather_chromosomes(const_cast<VulkanBatch&>(vb), which);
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
        words.invalidate();
        const auto* mapped = static_cast<const std::uint32_t*>(words.mapped());
        return {mapped, mapped + std::size_t(blocks) * 4};
    }

private:
    VulkanBatch& as_vulkan(Batch& batch) const {
        batch.check_no_breed_in_flight("vulkan backend");
        return own<VulkanBatch>(batch);
    }
    const VulkanBatch& as_vulkan(const Batch& batch) const {
        batch.check_no_breed_in_flight("vulkan backend");
        return own<VulkanBatch>(batch);
    }

    // Ops on device time where the queue has timestamps; else on the host timer, which the clock's name says.
    static OpRecorder op_recorder(const vk::Context& context) {
        if (!context.device_info().timestamps) return {"host timer (the compute queue family has no timestamps)", {}};
        return {"device timestamps", [&context] { return context.device_seconds(); }};
    }

    // The batch's problem's shaders, made once per problem: the context keys its pipelines by shader address, so
    // they live as long as the backend.
    const shaders::ProblemShaders& shaders_of(const VulkanBatch& batch) {
        const ProblemKernels* problem = batch.targets().problem;
        auto found = problem_shaders_.find(problem);
        if (found == problem_shaders_.end()) found = problem_shaders_.try_emplace(problem, *problem).first;
        return found->second;
    }

    // Mating reads across a whole population, so one population must fit one buffer (the breed reaches it through
    // the buffer's address): refused when the GA is set up, before any work.
    void check_population_fits_buffer(const VulkanBatch& batch) const {
        if (batch.plan.whole_groups) return;
        throw ResourceError("vulkan backend: one population of " + std::to_string(batch.shape().chromosomes) + " x " +
                            std::to_string(batch.shape().genes) + " genes exceeds the device's largest buffer of " +
                            std::to_string(batch.limits.max_buffer_bytes) +
                            " bytes, and mating reads across a whole population; use smaller populations or "
                            "--backend cpu");
    }

    VulkanBatch& ga_batch(Batch& batch) const {
        VulkanBatch& vb = as_vulkan(batch);
        check_ga_parameters(batch, vb.ga);
        return vb;
    }

    // After a run that wrote the costs.
    static std::span<const float> mapped_costs(const VulkanBatch& batch) {
        batch.costs.invalidate();
        return {static_cast<const float*>(batch.costs.mapped()), batch.layout().slots()};
    }

    vk::Buffer upload_buffer(const void* data, std::uint64_t bytes) {
        vk::Buffer buffer(context_, std::max<std::uint64_t>(bytes, 4), vk::MemoryUse::upload);
        context_.upload(buffer, 0, data, bytes);
        return buffer;
    }

    std::unique_ptr<vk::Sequence> record_initial(const VulkanBatch& batch, std::uint32_t round, bool write) {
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

    // Host-visible genes (lavapipe, unified memory): read in place.
    std::vector<float> read_mapped_chromosomes(const VulkanBatch& batch,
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
    std::vector<float> gather_chromosomes(VulkanBatch& batch, std::span<const std::pair<std::uint32_t, std::uint32_t>> which) {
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
    void prepare_migrants(VulkanBatch& batch, std::uint32_t count) {
        if (!batch.moves_offset.empty() && count <= batch.migrant_capacity) return;
        const std::uint64_t alignment = std::max<std::uint64_t>(16, context_.device_info().min_storage_buffer_offset_alignment);
        batch.migrant_capacity = std::max<std::uint32_t>({count, 64u, batch.migrant_capacity * 2});
        batch.migrants = vk::Buffer(context_, std::uint64_t(batch.migrant_capacity) * (batch.shape().genes + 1) * 4,
                                    vk::MemoryUse::upload);
        std::uint64_t pairs = 0;
        batch.moves_offset.clear();
        for (const TileChunk& chunk : batch.plan.chunks) {
            batch.moves_offset.push_back(pairs);
            const std::uint64_t region = std::min<std::uint64_t>(std::uint64_t(chunk.tiles) * batch.layout().tile_width,
                                                                 batch.migrant_capacity);
            pairs += 2 * (round_up(region * 8, alignment) / 8);
        }
        batch.moves = vk::Buffer(context_, pairs * 8, vk::MemoryUse::upload);
        batch.move_dispatch = vk::Buffer(context_, 2 * move_dispatch_stride() * batch.plan.chunks.size(), vk::MemoryUse::upload);
        batch.migrate_sequence.reset();
        batch.scatter_sequence.reset();
    }

    std::uint64_t move_dispatch_stride() const {
        return round_up(sizeof(shaders::GaMigrateDispatch),
                        std::max<std::uint64_t>(16, context_.device_info().min_storage_buffer_offset_alignment));
    }

    std::uint64_t region_pairs(const VulkanBatch& batch, std::size_t chunk) const {
        const std::uint64_t end = chunk + 1 < batch.moves_offset.size() ? batch.moves_offset[chunk + 1] : batch.moves.size() / 8;
        return (end - batch.moves_offset[chunk]) / 2;
    }

    // Writes the (global slot, migrant) pairs of one direction (0 gather, 1 scatter) into their chunks' regions,
    // as slots relative to the chunk, and each chunk's count.
    void write_moves(VulkanBatch& batch, int direction, std::vector<std::pair<std::uint64_t, std::uint32_t>> moves) {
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
            const shaders::GaMigrateDispatch counts{
                {(count + shaders::kMigrateWorkgroupSize - 1) / shaders::kMigrateWorkgroupSize, 1, 1}, count};
            std::memcpy(dispatch + (2 * k + std::size_t(direction)) * move_dispatch_stride(), &counts, sizeof(counts));
        }
        batch.moves.flush();
        batch.move_dispatch.flush();
    }

    // Gathers from every chunk (when `gather`), then, after a barrier, scatters into every chunk.
    std::unique_ptr<vk::Sequence> record_moves(const VulkanBatch& batch, bool gather) {
        const TileLayout& layout = batch.layout();
        auto sequence = std::make_unique<vk::Sequence>(context_);
        for (int direction = gather ? 0 : 1; direction < 2; ++direction) {
            const vk::Pipeline& pipeline =
                context_.pipeline(shaders::ga_migrate, {layout.tile_width, layout.genes, std::uint32_t(direction)});
            for (std::size_t k = 0; k < batch.plan.chunks.size(); ++k) {
                const TileChunk& chunk = batch.plan.chunks[k];
                const std::uint64_t pairs = region_pairs(batch, k);
                const std::uint64_t dispatch_offset = (2 * k + std::size_t(direction)) * move_dispatch_stride();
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

    // Each pair goes to the chunk that holds its first child (a chunk has a record for each of its slots), its
    // slots relative to the segment (buffer) that holds its population; then each chunk's dispatch counts.
    // Half 1's records follow half 0's in each chunk's region, from the next flush unit (the host never writes
    // into a unit the device may be reading); distinct first children make both fit its record a slot, and
    // children named twice, which would not, are refused.
    void write_pair_records(VulkanBatch& batch, const std::vector<BredPair>& pairs, std::uint32_t generation,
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

    std::unique_ptr<vk::Sequence> record_breed(const VulkanBatch& batch, const VulkanBatch::BreedHalf& half) {
        const TileLayout& layout = batch.layout();
        const vk::Pipeline& pipeline = context_.pipeline(
            shaders_of(batch).breed, {layout.tile_width, layout.genes, batch.targets().transforms,
                                static_cast<std::uint32_t>(batch.targets().cost), batch.targets().row_stride(),
                                batch.breed_workgroup});
        auto sequence = std::make_unique<vk::Sequence>(context_);
        for (std::size_t k = 0; k < batch.plan.chunks.size(); ++k) {
            const TileChunk& chunk = batch.plan.chunks[k];
            const std::uint64_t segment_tile = chunk.first_tile - chunk.first_tile_in_segment;
            const shaders::GaBreedPush push{batch.gene_segments[chunk.segment].device_address(),
                                            batch.costs.device_address() + segment_tile * batch.slot_tile_bytes(),
                                            static_cast<std::uint32_t>(segment_tile), layout.tiles_per_population,
                                            std::uint32_t(batch.ga.seed), std::uint32_t(batch.ga.seed >> 32)};
            const vk::BufferRange bindings[] = {
                {&batch.target_rows},
                {&batch.row_of_population},
                batch.children.binding(k),
                {&batch.ga_settings},
                {&batch.mutation_skips},
                {&half.dispatch, k * batch.dispatch_stride, sizeof(shaders::GaBreedDispatch)},
                {&batch.gene_ranges}};
            sequence->dispatch_indirect(pipeline, bindings, &push, half.dispatch, k * batch.dispatch_stride);
        }
        return sequence;
    }

    // Costs the tiles of `runs` ([begin, end) global tiles, ascending), chunk by chunk.
    std::unique_ptr<vk::Sequence> record_evaluate(const VulkanBatch& batch,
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
    static std::uint32_t slot_workgroups(const TileLayout& layout, std::uint64_t tiles) {
        const std::uint64_t slots = tiles * layout.tile_width;
        return std::uint32_t((slots + shaders::kSlotWorkgroupSize - 1) / shaders::kSlotWorkgroupSize);
    }

    vk::Context context_;
    OpRecorder ops_ = op_recorder(context_);
    ThreadPool host_threads_;
    const bool overlaps_ = overlaps_host_and_device(context_.device_info());
    std::map<const ProblemKernels*, shaders::ProblemShaders> problem_shaders_;
};

}  // namespace

std::unique_ptr<Backend> make_vulkan_backend(std::optional<std::uint32_t> device_index) {
    return std::make_unique<VulkanBackend>(device_index);
}

}  // namespace pe
