// The CPU backend: the kernels of kernels/ run over the same tile order as the shaders, a tile per task on
// every core, the lanes of a tile vectorised by the compiler.
#include <unistd.h>

#include <limits>
#include <sstream>
#include <thread>

#include "backend.hpp"
#include "backends/ql_learners.hpp"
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

// Chromosome-major: a child reads its parents gene after gene from random places, so each chromosome's genes
// must be contiguous to cost a handful of cache lines rather than one line per gene.
constexpr std::uint32_t kCpuTileWidth = 1;

class CpuBatch final : public Batch {
public:
    CpuBatch(const BatchShape& shape, Targets targets) : Batch(shape, std::move(targets), kCpuTileWidth) {
        genes.assign(layout().gene_floats(), 0.0f);
        costs.assign(layout().slots(), 0.0f);
    }
    std::vector<float> genes;   // tile order
    std::vector<float> costs;   // tile order
    GaParameters ga;
};

// The learnt values of one chromosome accumulate gene by gene, as in the shaders.
class RunningCost {
public:
    RunningCost(const Targets& targets, std::uint32_t population)
        : row_(targets.rows.data() + std::uint64_t(targets.row_of_population[population]) * targets.row_stride()),
          transforms_(targets.transforms),
          kind_(static_cast<uint>(targets.cost)) {
        std::copy(row_, row_ + transforms_, pose_);
    }

    // Genes arrive in order, g = 0, 1, ...: the transform cycles without a division per gene.
    void add(uint g, float gene) {
        float& learnt = pose_[transform_];
        transform_ = transform_ + 1 == transforms_ ? 0 : transform_ + 1;
        learnt += gene;
        sum_ += kernel::cost_term(kind_, learnt, row_[transforms_ + g]);
    }
    float finish(uint genes) const { return kernel::cost_finish(kind_, sum_, genes); }

private:
    const float* row_;
    uint transforms_;
    uint kind_;
    float pose_[64];   // Targets::validate allows at most 64 transforms; no allocation per child
    uint transform_ = 0;
    float sum_ = 0.0f;
};

glm::uvec2 philox_key(std::uint64_t seed) { return {std::uint32_t(seed), std::uint32_t(seed >> 32)}; }

// The binary search of ga_breed.comp over one setting's thresholds.
uint mutation_skip(const std::uint32_t* thresholds, uint genes, uint word) {
    const uint u = word >> 1u;
    uint low = 0;
    uint high = genes;
    while (low < high) {
        const uint middle = (low + high) / 2u;
        if (thresholds[middle] <= u) low = middle + 1u;
        else high = middle;
    }
    return low;
}

// Costs up to kLanes consecutive chromosomes of one population at once: their genes are first transposed into
// gene-major lanes, then summed lane by lane for each gene, so the compiler vectorises across chromosomes while
// each chromosome's sum keeps the shaders' order.
constexpr std::uint32_t kLanes = 8;

template <uint kCost>
void evaluate_block(CpuBatch& batch, std::uint32_t population, std::uint32_t first, uint lanes, std::vector<float>& transposed) {
    const TileLayout& layout = batch.layout();
    const Targets& targets = batch.targets();
    const uint transforms = targets.transforms;
    const uint genes = layout.genes;
    const float* row = targets.rows.data() + std::uint64_t(targets.row_of_population[population]) * targets.row_stride();
    const float* block = batch.genes.data() + layout.gene(population, first, 0);
    transposed.resize(std::size_t(genes) * kLanes);
    for (uint lane = 0; lane < kLanes; ++lane) {
        const float* chromosome = block + std::size_t(lane < lanes ? lane : 0) * genes;
        for (uint g = 0; g < genes; ++g) transposed[std::size_t(g) * kLanes + lane] = chromosome[g];
    }

    // Loops over a width the compiler cannot fold, so its loop vectoriser (not a full unroll into scalars)
    // takes the lanes.
    const uint width = transposed.size() / genes;
    float pose[kLanes * 64];   // transforms x lanes; Targets::validate allows up to 64 transforms
    float sum[kLanes] = {};
    for (uint t = 0; t < transforms; ++t)
        for (uint lane = 0; lane < width; ++lane) pose[t * kLanes + lane] = row[t];
    for (uint g = 0; g < genes; g += transforms) {
        for (uint t = 0; t < transforms; ++t) {
            const float original = row[transforms + g + t];
            const float* gene = transposed.data() + std::size_t(g + t) * kLanes;
            float* learnt = pose + t * kLanes;
            for (uint lane = 0; lane < width; ++lane) {
                learnt[lane] += gene[lane];
                sum[lane] += kernel::cost_term(kCost, learnt[lane], original);
            }
        }
    }
    for (uint lane = 0; lane < lanes; ++lane) {
        batch.costs[layout.slot(population, first + lane)] = kernel::cost_finish(kCost, sum[lane], genes);
    }
}

class CpuBackend final : public Backend {
public:
    explicit CpuBackend(unsigned threads) : pool_(threads) {}

    std::string name() const override { return "cpu"; }
    ThreadPool& threads() override { return pool_; }
    BackendLimits limits() const override {
        const std::uint64_t unbounded = std::numeric_limits<std::uint64_t>::max();
        return {unbounded, std::numeric_limits<std::uint32_t>::max(), 1, unbounded, available_memory_bytes()};
    }
    QlLearned learn_ql(const QlProblem& problem, const QlSchedule& schedule) override {
        return learn_ql_on_cpu(pool_, problem, schedule);
    }
    std::string device_description() const override {
        std::ostringstream out;
        out << "CPU, " << pool_.size() << " threads";
        return out.str();
    }

    std::unique_ptr<Batch> create_batch(const BatchShape& shape, Targets targets) override {
        shape.validate();
        const std::uint64_t needed = batch_bytes(shape, targets, kCpuTileWidth);
        const std::uint64_t available = available_memory_bytes();
        if (available && needed > available) {
            throw ResourceError("cpu backend: a batch of " + shape.to_string() + " needs " + std::to_string(needed) +
                                " bytes; " + std::to_string(available) + " bytes of memory are available");
        }
        return std::make_unique<CpuBatch>(shape, std::move(targets));
    }

    void write_genes(Batch& batch, std::span<const float> genes) override {
        as_cpu(batch).genes = to_tile_order(batch.shape(), batch.layout(), genes);
    }

    std::vector<float> read_genes(const Batch& batch) override {
        return from_tile_order(batch.shape(), batch.layout(), static_cast<const CpuBatch&>(batch).genes);
    }

    void evaluate(Batch& batch, std::span<float> costs) override {
        CpuBatch& cpu = as_cpu(batch);
        batch.check_cost_span(costs);
        const bool rmse = batch.targets().cost == CostKind::root_mean_square;
        const std::uint32_t n = batch.shape().chromosomes;
        const std::uint32_t blocks_per_population = (n + kLanes - 1) / kLanes;
        pool_.parallel_for(std::uint64_t(batch.shape().populations) * blocks_per_population,
                           [&](std::uint64_t begin, std::uint64_t end) {
            std::vector<float> transposed;
            for (std::uint64_t b = begin; b < end; ++b) {
                const auto population = std::uint32_t(b / blocks_per_population);
                const auto first = std::uint32_t(b % blocks_per_population) * kLanes;
                const uint lanes = std::min(kLanes, n - first);
                if (rmse) evaluate_block<kernel::COST_ROOT_MEAN_SQUARE>(cpu, population, first, lanes, transposed);
                else evaluate_block<kernel::COST_MEAN_ABSOLUTE>(cpu, population, first, lanes, transposed);
            }
        });
        slots_to_chromosome_major(batch.shape(), batch.layout(), cpu.costs, costs);
    }

    void set_ga_parameters(Batch& batch, const GaParameters& parameters) override {
        check_ga_parameters(batch, parameters);
        as_cpu(batch).ga = parameters;
    }

    void score_initial_candidates(Batch& batch, std::uint32_t round, std::span<float> costs) override {
        batch.check_cost_span(costs);
        check_ga_parameters(batch, as_cpu(batch).ga);
        const std::uint32_t n = batch.shape().chromosomes;
        initial_population(as_cpu(batch), [&](std::uint32_t, std::uint32_t c) { return round * n + c; }, false);
        slots_to_chromosome_major(batch.shape(), batch.layout(), as_cpu(batch).costs, costs);
    }

    void write_initial_population(Batch& batch, std::span<const std::uint32_t> chosen, std::span<float> costs) override {
        batch.check_cost_span(costs);
        check_ga_parameters(batch, as_cpu(batch).ga);
        if (chosen.size() != batch.shape().chromosome_count()) throw InputError("initial population: one choice per slot needed");
        const std::uint32_t n = batch.shape().chromosomes;
        initial_population(as_cpu(batch), [&](std::uint32_t p, std::uint32_t c) { return chosen[std::size_t(p) * n + c]; },
                           true);
        slots_to_chromosome_major(batch.shape(), batch.layout(), as_cpu(batch).costs, costs);
    }

    void breed(Batch& batch, std::uint32_t generation, std::span<const ChildRecord> children,
               std::span<float> child_costs) override {
        CpuBatch& cpu = as_cpu(batch);
        check_children(batch, children, child_costs);
        check_ga_parameters(batch, cpu.ga);
        pool_.parallel_for(children.size(), [&](std::uint64_t begin, std::uint64_t end) {
            for (std::uint64_t i = begin; i < end; ++i) child_costs[i] = breed_child(cpu, generation, children[i]);
        });
    }

    void migrate(Batch& batch, std::span<const Migration> migrations) override {
        check_migrations(batch, migrations);
        std::vector<std::pair<std::uint32_t, std::uint32_t>> sources, destinations;
        for (const Migration& m : migrations) {
            sources.push_back({m.from_population, m.from_chromosome});
            destinations.push_back({m.to_population, m.to_chromosome});
        }
        const std::vector<float> genes = read_chromosomes(batch, sources);
        std::vector<float> costs;
        for (auto [p, c] : sources) costs.push_back(as_cpu(batch).costs[batch.layout().slot(p, c)]);
        write_chromosomes(batch, destinations, genes, costs);
    }

    void write_chromosomes(Batch& batch, std::span<const std::pair<std::uint32_t, std::uint32_t>> which,
                           std::span<const float> genes, std::span<const float> costs) override {
        check_written_chromosomes(batch, which, genes, costs);
        CpuBatch& cpu = as_cpu(batch);
        const TileLayout& layout = batch.layout();
        for (std::size_t i = 0; i < which.size(); ++i) {
            const auto [p, c] = which[i];
            for (std::uint32_t g = 0; g < layout.genes; ++g) cpu.genes[layout.gene(p, c, g)] = genes[i * layout.genes + g];
            cpu.costs[layout.slot(p, c)] = costs[i];
        }
    }

    std::vector<float> read_chromosomes(const Batch& batch,
                                        std::span<const std::pair<std::uint32_t, std::uint32_t>> which) override {
        const CpuBatch& cpu = static_cast<const CpuBatch&>(batch);
        const TileLayout& layout = batch.layout();
        std::vector<float> genes;
        genes.reserve(which.size() * layout.genes);
        for (auto [p, c] : which) {
            check_chromosome(batch, p, c);
            for (std::uint32_t g = 0; g < layout.genes; ++g) genes.push_back(cpu.genes[layout.gene(p, c, g)]);
        }
        return genes;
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

    template <typename CandidateOf>
    void initial_population(CpuBatch& batch, CandidateOf candidate_of, bool write) {
        const TileLayout& layout = batch.layout();
        const BatchShape& shape = batch.shape();
        const glm::uvec2 key = philox_key(batch.ga.seed);
        pool_.parallel_for(shape.chromosome_count(), [&](std::uint64_t begin, std::uint64_t end) {
            for (std::uint64_t i = begin; i < end; ++i) {
                const auto p = std::uint32_t(i / shape.chromosomes);
                const auto c = std::uint32_t(i % shape.chromosomes);
                const float range = batch.ga.populations[p].gene_range;
                kernel::Stream stream = kernel::stream_begin(key, candidate_of(p, c), batch.ga.populations[p].random_stream,
                                                             kernel::stream_tag(0u, kernel::PURPOSE_INITIAL_GENES));
                RunningCost cost(batch.targets(), p);
                for (uint g = 0; g < layout.genes; ++g) {
                    const float gene = kernel::philox_symmetric(kernel::stream_word(stream), range);
                    stream = kernel::stream_advance(stream);
                    if (write) batch.genes[layout.gene(p, c, g)] = gene;
                    cost.add(g, gene);
                }
                batch.costs[layout.slot(p, c)] = cost.finish(layout.genes);
            }
        });
    }

    // ga_breed.comp's main, for one child.
    static float breed_child(CpuBatch& batch, std::uint32_t generation, const ChildRecord& child) {
        const TileLayout& layout = batch.layout();
        const uint genes = layout.genes;
        const PopulationGaSettings& setting = batch.ga.populations[child.population];
        const std::uint32_t* thresholds = batch.ga.mutation_skips.data() + setting.mutation_table;
        const bool sibling = (child.child_index & 1u) == 1u;
        const std::uint32_t father = sibling ? child.mother : child.father;
        const std::uint32_t mother = sibling ? child.father : child.mother;
        const glm::uvec2 key = philox_key(batch.ga.seed);

        kernel::Stream pair = kernel::stream_begin(key, child.child_index >> 1u, setting.random_stream,
                                                   kernel::stream_tag(generation, kernel::PURPOSE_PAIR_DRAWS));
        uint first_cut = 0;
        uint second_cut = 0;
        if (setting.mating == kernel::MATING_TWO_POINT) {
            first_cut = kernel::stream_word(pair) % (genes + 1u);
            pair = kernel::stream_advance(pair);
            second_cut = kernel::stream_word(pair) % (genes + 1u);
            if (first_cut > second_cut) std::swap(first_cut, second_cut);
        }
        kernel::Stream mutation = kernel::stream_begin(key, child.child_index, setting.random_stream,
                                                       kernel::stream_tag(generation, kernel::PURPOSE_MUTATION));
        uint next_mutation = mutation_skip(thresholds, genes, kernel::stream_word(mutation));
        mutation = kernel::stream_advance(mutation);

        RunningCost cost(batch.targets(), child.population);
        // Consecutive genes of one chromosome lie tile_width floats apart.
        const std::size_t stride = layout.tile_width;
        const float* father_genes = batch.genes.data() + layout.gene(child.population, father, 0);
        const float* mother_genes = batch.genes.data() + layout.gene(child.population, mother, 0);
        float* child_genes = batch.genes.data() + layout.gene(child.population, child.chromosome, 0);
        uint mask = 0;
        for (uint i = 0; i < genes; ++i) {
            const float from_father = father_genes[i * stride];
            const float from_mother = mother_genes[i * stride];
            float gene;
            if (setting.mating == kernel::MATING_TWO_POINT) {
                gene = kernel::crossover_takes_other(i, first_cut, second_cut) ? from_mother : from_father;
            } else if (setting.mating == kernel::MATING_UNIFORM) {
                if (i % 32u == 0u) {
                    mask = kernel::stream_word(pair);
                    pair = kernel::stream_advance(pair);
                }
                gene = ((mask >> (i % 32u)) & 1u) == 1u ? from_mother : from_father;
            } else {
                float b = setting.blend_rate;
                if (b < 0.0f) {
                    b = kernel::philox_unit_float(kernel::stream_word(pair));
                    pair = kernel::stream_advance(pair);
                }
                gene = kernel::blend(b, from_father, from_mother);
            }
            if (i == next_mutation) {
                gene = kernel::philox_symmetric(kernel::stream_word(mutation), setting.gene_range);
                mutation = kernel::stream_advance(mutation);
                next_mutation = i + 1u + mutation_skip(thresholds, genes, kernel::stream_word(mutation));
                mutation = kernel::stream_advance(mutation);
            }
            child_genes[i * stride] = gene;
            cost.add(i, gene);
        }
        const float result = cost.finish(genes);
        batch.costs[layout.slot(child.population, child.chromosome)] = result;
        return result;
    }

    ThreadPool pool_;
};

}  // namespace

std::unique_ptr<Backend> make_cpu_backend(unsigned threads) { return std::make_unique<CpuBackend>(threads); }

}  // namespace pe
