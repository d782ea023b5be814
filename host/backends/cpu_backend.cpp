// The CPU backend: the kernels of kernels/ run over the same tile order as the shaders, a tile per task on
// every core, the lanes of a tile vectorised by the compiler.
#include <unistd.h>

#include <sstream>
#include <thread>

#include "backend.hpp"
#include "errors.hpp"
#include "kernel_math.hpp"
#include "thread_pool.hpp"

namespace pe {
namespace {

std::uint64_t available_memory_bytes() {
    const long pages = sysconf(_SC_AVPHYS_PAGES);
    const long page_size = sysconf(_SC_PAGE_SIZE);
    return pages > 0 && page_size > 0 ? std::uint64_t(pages) * std::uint64_t(page_size) : 0;
}

class CpuBatch final : public Batch {
public:
    CpuBatch(const BatchShape& shape, Targets targets) : Batch(shape, std::move(targets)) {
        genes.assign(layout().gene_floats(), 0.0f);
        costs.assign(layout().slots(), 0.0f);
    }
    std::vector<float> genes;   // tile order
    std::vector<float> costs;   // tile order
};

template <uint kCost>
void evaluate_tile(CpuBatch& batch, std::uint64_t tile, std::vector<float>& pose, std::vector<float>& sum) {
    const TileLayout& layout = batch.layout();
    const Targets& targets = batch.targets();
    const uint width = layout.tile_width;
    const uint transforms = targets.transforms;
    const uint genes = layout.genes;
    const std::uint32_t population = static_cast<std::uint32_t>(tile / layout.tiles_per_population);
    const float* row = targets.rows.data() + std::uint64_t(targets.row_of_population[population]) * targets.row_stride();
    const float* tile_genes = batch.genes.data() + tile * layout.tile_floats();

    for (uint t = 0; t < transforms; ++t)
        for (uint lane = 0; lane < width; ++lane) pose[t * width + lane] = row[t];
    std::fill(sum.begin(), sum.begin() + width, 0.0f);
    for (uint g = 0; g < genes; g += transforms) {
        for (uint t = 0; t < transforms; ++t) {
            const float original = row[transforms + g + t];
            const float* gene = tile_genes + kernel::gene_index(0, 0, g + t, genes, width);
            float* learnt = pose.data() + t * width;
            for (uint lane = 0; lane < width; ++lane) {
                learnt[lane] += gene[lane];
                sum[lane] += kernel::cost_term(kCost, learnt[lane], original);
            }
        }
    }
    float* out = batch.costs.data() + kernel::chromosome_index(uint(tile), 0, width);
    for (uint lane = 0; lane < width; ++lane) out[lane] = kernel::cost_finish(kCost, sum[lane], genes);
}

class CpuBackend final : public Backend {
public:
    explicit CpuBackend(unsigned threads) : pool_(threads) {}

    std::string name() const override { return "cpu"; }
    ThreadPool& threads() override { return pool_; }
    std::string device_description() const override {
        std::ostringstream out;
        out << "CPU, " << pool_.size() << " threads";
        return out.str();
    }

    std::unique_ptr<Batch> create_batch(const BatchShape& shape, Targets targets) override {
        shape.validate();
        const std::uint64_t needed = batch_bytes(shape, targets);
        const std::uint64_t available = available_memory_bytes();
        if (available && needed > available) {
            throw ResourceError("cpu backend: a batch of " + shape.to_string() + " needs " + std::to_string(needed) +
                                " bytes; " + std::to_string(available) + " bytes of memory are available");
        }
        return std::make_unique<CpuBatch>(shape, std::move(targets));
    }

    void write_genes(Batch& batch, std::span<const float> genes) override {
        as_cpu(batch).genes = to_tile_order(batch.shape(), genes);
    }

    std::vector<float> read_genes(const Batch& batch) override {
        return from_tile_order(batch.shape(), static_cast<const CpuBatch&>(batch).genes);
    }

    void evaluate(Batch& batch, std::span<float> costs) override {
        CpuBatch& cpu = as_cpu(batch);
        batch.check_cost_span(costs);
        const bool rmse = batch.targets().cost == CostKind::root_mean_square;
        pool_.parallel_for(batch.layout().tile_count, [&](std::uint64_t begin, std::uint64_t end) {
            std::vector<float> pose(std::size_t(batch.targets().transforms) * batch.layout().tile_width);
            std::vector<float> sum(batch.layout().tile_width);
            for (std::uint64_t tile = begin; tile < end; ++tile) {
                if (rmse) evaluate_tile<kernel::COST_ROOT_MEAN_SQUARE>(cpu, tile, pose, sum);
                else evaluate_tile<kernel::COST_MEAN_ABSOLUTE>(cpu, tile, pose, sum);
            }
        });
        slots_to_chromosome_major(batch.shape(), cpu.costs, costs);
    }

    std::vector<std::uint32_t> philox_blocks(std::uint64_t seed, std::array<std::uint32_t, 4> first,
                                             std::uint32_t blocks) override {
        std::vector<std::uint32_t> words(std::size_t(blocks) * 4);
        const glm::uvec2 key(std::uint32_t(seed), std::uint32_t(seed >> 32));
        pool_.parallel_for(blocks, [&](std::uint64_t begin, std::uint64_t end) {
            for (std::uint64_t i = begin; i < end; ++i) {
                glm::uvec4 block = kernel::philox4x32_10(glm::uvec4(first[0] + std::uint32_t(i), first[1], first[2], first[3]), key);
                for (int w = 0; w < 4; ++w) words[i * 4 + w] = block[w];
            }
        });
        return words;
    }

private:
    static CpuBatch& as_cpu(Batch& batch) { return static_cast<CpuBatch&>(batch); }

    ThreadPool pool_;
};

}  // namespace

std::unique_ptr<Backend> make_cpu_backend(unsigned threads) { return std::make_unique<CpuBackend>(threads); }

}  // namespace pe
