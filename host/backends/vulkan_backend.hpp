// The Vulkan backend: genes live in device buffers for the life of a batch, split into chunks that respect the
// device's binding, allocation and workgroup-count limits; work is recorded once per batch and resubmitted.
// Its members are defined by what they do: vulkan_backend.cpp (batches, their buffers, costs and the initial
// population), vulkan_breed.cpp (pair records and a breed's halves), vulkan_moves.cpp (migration and the
// chromosomes the host reads and writes).
#pragma once
#include <array>
#include <map>
#include <memory>
#include <span>
#include <vector>

#include "../backend.hpp"
#include "op_recorder.hpp"
#include "shaders.hpp"
#include "vulkan_batch_plan.hpp"
#include "../thread_pool.hpp"
#include "../tile_plan.hpp"
#include "../vulkan/context.hpp"

namespace pe {

class VulkanBatch final : public Batch {
public:
    VulkanBatch(vk::Context& context, const BatchShape& shape, Targets targets_in);

    std::uint64_t gene_tile_bytes() const { return layout().tile_floats() * 4; }
    std::uint64_t slot_tile_bytes() const { return std::uint64_t(layout().tile_width) * 4; }

    vk::BufferRange genes_of(const TileChunk& chunk) const {
        return {&gene_segments[chunk.segment], chunk.first_tile_in_segment * gene_tile_bytes(),
                chunk.tiles * gene_tile_bytes()};
    }
    // Dispatch records (each its own binding) lie this far apart in their buffers.
    std::uint64_t move_dispatch_stride() const { return round_up(sizeof(shaders::GaMigrateDispatch), slack.alignment); }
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

class VulkanBackend final : public Backend {
public:
    explicit VulkanBackend(std::optional<std::uint32_t> device_index);

    std::string name() const override { return "vulkan"; }
    ThreadPool& threads() override { return host_threads_; }
    BackendLimits limits() const override;
    OpTimes op_times() const override { return ops_.times(); }
    std::unique_ptr<QlSession> start_ql(const QlProblem& problem, const QlSchedule& schedule) override;
    std::string device_description() const override;

    std::unique_ptr<Batch> make_batch(const BatchShape& shape, Targets targets) override;
    void write_genes(Batch& batch, std::span<const float> genes) override;
    std::vector<float> read_genes(const Batch& batch) override;
    void evaluate(Batch& batch, std::span<float> costs) override;
    void evaluate_populations(Batch& batch, std::span<const std::uint32_t> populations, std::span<float> costs) override;
    void set_target_rows(Batch& batch, std::span<const std::uint32_t> rows, std::span<const float> values) override;
    void set_ga_parameters(Batch& batch, const GaParameters& parameters) override;
    void score_initial_candidates(Batch& batch, std::uint32_t round, std::span<float> costs) override;
    void write_initial_population(Batch& batch, std::span<const std::uint32_t> chosen, std::span<float> costs) override;
    std::vector<std::uint32_t> philox_blocks(std::uint64_t seed, std::array<std::uint32_t, 4> first,
                                             std::uint32_t blocks) override;

    bool breeds_apart_from_host() const override { return overlaps_; }
    void submit_breed(Batch& batch, std::uint32_t half_index, std::uint32_t generation,
                      std::span<const ChildRecord> children, std::span<float> child_costs) override;
    void complete_breed(Batch& batch, std::uint32_t half_index) override;

    void migrate(Batch& batch, std::span<const Migration> migrations) override;
    void write_chromosomes(Batch& batch, std::span<const std::pair<std::uint32_t, std::uint32_t>> which,
                           std::span<const float> genes, std::span<const float> costs) override;
    std::vector<float> read_chromosomes(const Batch& batch,
                                        std::span<const std::pair<std::uint32_t, std::uint32_t>> which) override;

private:
    VulkanBatch& as_vulkan(Batch& batch) const;
    const VulkanBatch& as_vulkan(const Batch& batch) const;
    static OpRecorder op_recorder(const vk::Context& context);
    const shaders::ProblemShaders& shaders_of(const VulkanBatch& batch);
    void check_population_fits_buffer(const VulkanBatch& batch) const;
    VulkanBatch& ga_batch(Batch& batch) const;
    static std::span<const float> mapped_costs(const VulkanBatch& batch);
    vk::Buffer upload_buffer(const void* data, std::uint64_t bytes);
    std::unique_ptr<vk::Sequence> record_initial(const VulkanBatch& batch, std::uint32_t round, bool write);
    std::unique_ptr<vk::Sequence> record_evaluate(const VulkanBatch& batch,
                                                  const std::vector<std::pair<std::uint64_t, std::uint64_t>>& runs);
    static std::uint32_t slot_workgroups(const TileLayout& layout, std::uint64_t tiles);

    // vulkan_breed.cpp
    void write_pair_records(VulkanBatch& batch, const std::vector<BredPair>& pairs, std::uint32_t generation,
                            std::uint32_t half_index);
    std::unique_ptr<vk::Sequence> record_breed(const VulkanBatch& batch, const VulkanBatch::BreedHalf& half);

    // vulkan_moves.cpp
    std::vector<float> read_mapped_chromosomes(const VulkanBatch& batch,
                                               std::span<const std::pair<std::uint32_t, std::uint32_t>> which) const;
    std::vector<float> gather_chromosomes(VulkanBatch& batch, std::span<const std::pair<std::uint32_t, std::uint32_t>> which);
    void prepare_migrants(VulkanBatch& batch, std::uint32_t count);
    std::uint64_t region_pairs(const VulkanBatch& batch, std::size_t chunk) const;
    void write_moves(VulkanBatch& batch, int direction, std::vector<std::pair<std::uint64_t, std::uint32_t>> moves);
    std::unique_ptr<vk::Sequence> record_moves(const VulkanBatch& batch, bool gather);

    vk::Context context_;
    OpRecorder ops_;
    ThreadPool host_threads_;
    const bool overlaps_;
    std::map<const ProblemKernels*, shaders::ProblemShaders> problem_shaders_;
};

}  // namespace pe
