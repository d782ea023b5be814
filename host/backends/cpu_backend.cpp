// The CPU backend: the GA kernels of kernels/ga_ops.h in SIMD lanes (backends/cpu_ga_lanes.cpp), 16 pairs,
// candidates or chromosomes of one population per call, the calls spread over every core.
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <limits>
#include <new>
#include <numeric>
#include <sstream>
#include <thread>

#include "../backend.hpp"
#include "cpu_ga_lanes.hpp"
#include "op_recorder.hpp"
#include "ql_learners.hpp"
#include "../errors.hpp"
#include "../kernel_math.hpp"
#include "../thread_pool.hpp"

namespace pe {
namespace {

// Chromosome-major: a child reads its parents gene after gene from random places, so each chromosome's genes
// must be contiguous to cost a handful of cache lines rather than one line per gene.
constexpr std::uint32_t kCpuTileWidth = 1;

// Genes in transparent huge pages where the kernel offers them on request (madvise mode): a 10^6 x 150 batch
// then takes a few hundred page faults to fill instead of 150000, which on a virtual machine cost seconds. The
// memory comes from the global operator new (a large block is fresh mmap pages, untouched until filled), so that a
// failure reaches whatever reports it (the CLI names the bytes asked); the advice covers its whole pages.
template <typename T>
struct HugePageAllocator {
    using value_type = T;
    HugePageAllocator() = default;
    template <typename U>
    HugePageAllocator(const HugePageAllocator<U>&) {}
    T* allocate(std::size_t count) {
        const std::size_t bytes = count * sizeof(T);
        void* memory = ::operator new(bytes);
        const auto page = std::uintptr_t(sysconf(_SC_PAGE_SIZE));
        const std::uintptr_t first = (std::uintptr_t(memory) + page - 1) / page * page;
        const std::uintptr_t end = (std::uintptr_t(memory) + bytes) / page * page;
        if (end > first) madvise(reinterpret_cast<void*>(first), end - first, MADV_HUGEPAGE);
        return static_cast<T*>(memory);
    }
    void deallocate(T* memory, std::size_t) { ::operator delete(memory); }
    template <typename U>
    bool operator==(const HugePageAllocator<U>&) const { return true; }
};

class CpuBatch final : public Batch {
public:
    CpuBatch(const BatchShape& shape, Targets targets)
        : Batch(shape, std::move(targets), kCpuTileWidth), kernels(cpu_lanes::lanes_for(*this->targets().problem)) {
        genes.assign(layout().gene_floats(), 0.0f);
        costs.assign(layout().slots(), 0.0f);
    }
    const cpu_lanes::LaneKernels& kernels;   // the problem's, for this CPU
    std::vector<float, HugePageAllocator<float>> genes;   // tile order
    std::vector<float> costs;   // tile order
    GaParameters ga;
};

// What the lane kernels of population p read and write.
cpu_lanes::PopulationView view_of(CpuBatch& batch, std::uint32_t population) {
    const Targets& targets = batch.targets();
    const bool set = !batch.ga.populations.empty();
    const float* ranges = set ? batch.ga.gene_ranges.data() + batch.ga.populations[population].gene_range_table : nullptr;
    return {batch.genes.data() + batch.layout().gene(population, 0, 0),
            targets.rows.data() + std::uint64_t(targets.row_of_population[population]) * targets.row_stride(),
            ranges, batch.layout().genes, targets.transforms, static_cast<std::uint32_t>(targets.cost),
            set ? batch.ga.populations[population].mutation_threshold : 0};
}

cpu_lanes::PopulationDraws draws_of(const CpuBatch& batch, std::uint32_t population, std::uint32_t generation) {
    const PopulationGaSettings& s = batch.ga.populations[population];
    return {kernel_mating(s.mating), s.blend_rate, s.random_stream, batch.ga.seed, generation};
}

// Runs of at most kCpuLanes consecutive items of one population: (population, first item, count).
struct LaneGroup {
    std::uint32_t population;
    std::uint32_t first;
    std::uint32_t count;
};

std::vector<LaneGroup> lane_groups(std::span<const std::uint32_t> populations, std::uint32_t per_population) {
    std::vector<LaneGroup> groups;
    for (std::uint32_t p : populations)
        for (std::uint32_t first = 0; first < per_population; first += cpu_lanes::kCpuLanes)
            groups.push_back({p, first, std::min(cpu_lanes::kCpuLanes, per_population - first)});
    return groups;
}

std::vector<std::uint32_t> every_population(const Batch& batch) {
    std::vector<std::uint32_t> every(batch.shape().populations);
    std::iota(every.begin(), every.end(), 0u);
    return every;
}

std::vector<LaneGroup> lane_groups(std::span<const BredPair> pairs) {
    std::vector<LaneGroup> groups;
    for (std::uint32_t i = 0; i < pairs.size(); ++i) {
        const bool extends = !groups.empty() && groups.back().population == pairs[i].population &&
                             groups.back().count < cpu_lanes::kCpuLanes;
        if (extends) ++groups.back().count;
        else groups.push_back({pairs[i].population, i, 1});
    }
    return groups;
}

class CpuBackend final : public Backend {
public:
    explicit CpuBackend(unsigned threads) : pool_(threads) {}

    std::string name() const override { return "cpu"; }
    ThreadPool& threads() override { return pool_; }
    BackendLimits limits() const override {
        const std::uint64_t unbounded = std::numeric_limits<std::uint64_t>::max();
        return {unbounded, std::numeric_limits<std::uint32_t>::max(), 1, unbounded, available_host_memory_bytes()};
    }
    OpTimes op_times() const override { return ops_.times(); }
    std::unique_ptr<QlSession> start_ql(const QlProblem& problem, const QlSchedule& schedule) override {
        return start_ql_on_cpu(pool_, problem, schedule);
    }
    std::string device_description() const override {
        std::ostringstream out;
        out << "CPU, " << pool_.size() << " threads, " << cpu_lanes::lanes_for(problems::walk()).instruction_set << " lanes";
        return out.str();
    }

    std::unique_ptr<Batch> make_batch(const BatchShape& shape, Targets targets) override {
        shape.validate();
        check_host_memory(batch_bytes(shape, targets, kCpuTileWidth), "cpu backend: a batch of " + shape.to_string());
        // The lane kernels address a population's genes with 32-bit signed offsets (AVX-512 gathers).
        if (std::uint64_t(shape.chromosomes) * shape.genes >= (std::uint64_t(1) << 31)) {
            throw ResourceError("cpu backend: a population of " + std::to_string(shape.chromosomes) + " x " +
                                std::to_string(shape.genes) + " genes exceeds 2^31 genes");
        }
        return std::make_unique<CpuBatch>(shape, std::move(targets));
    }

    void write_genes(Batch& batch, std::span<const float> genes) override {
        const TimedOp timed(ops_, Op::transfer);
        const std::vector<float> tiled = to_tile_order(batch.shape(), batch.layout(), genes);
        as_cpu(batch).genes.assign(tiled.begin(), tiled.end());
    }

    std::vector<float> read_genes(const Batch& batch) override {
        const TimedOp timed(ops_, Op::transfer);
        return from_tile_order(batch.shape(), batch.layout(), as_cpu(batch).genes);
    }

    void evaluate(Batch& batch, std::span<float> costs) override {
        const TimedOp timed(ops_, Op::evaluate);
        batch.check_cost_span(costs);
        cost_populations(as_cpu(batch), every_population(batch));
        slots_to_chromosome_major(batch.shape(), batch.layout(), as_cpu(batch).costs, costs);
    }

    void evaluate_populations(Batch& batch, std::span<const std::uint32_t> populations, std::span<float> costs) override {
        const TimedOp timed(ops_, Op::evaluate);
        check_populations(batch, populations, costs);
        CpuBatch& cpu = as_cpu(batch);
        cost_populations(cpu, populations);
        slots_to_chromosome_major(batch.layout(), batch.shape().chromosomes, cpu.costs, populations, costs);
    }

    // The kernels read the host's targets: replacing them is all there is to do.
    void set_target_rows(Batch& batch, std::span<const std::uint32_t> rows, std::span<const float> values) override {
        const TimedOp timed(ops_, Op::transfer);
        batch.replace_target_rows(rows, values);
    }

    void set_ga_parameters(Batch& batch, const GaParameters& parameters) override {
        check_ga_parameters(batch, parameters);
        as_cpu(batch).ga = parameters;
    }

    void score_initial_candidates(Batch& batch, std::uint32_t round, std::span<float> costs) override {
        const TimedOp timed(ops_, Op::init);
        batch.check_cost_span(costs);
        check_ga_parameters(batch, as_cpu(batch).ga);
        check_candidate_round(batch, round);
        const std::uint32_t n = batch.shape().chromosomes;
        initial_population(as_cpu(batch), [&](std::uint32_t, std::uint32_t c) { return round * n + c; }, false);
        slots_to_chromosome_major(batch.shape(), batch.layout(), as_cpu(batch).costs, costs);
    }

    void write_initial_population(Batch& batch, std::span<const std::uint32_t> chosen, std::span<float> costs) override {
        const TimedOp timed(ops_, Op::init);
        batch.check_cost_span(costs);
        check_ga_parameters(batch, as_cpu(batch).ga);
        if (chosen.size() != batch.shape().chromosome_count()) throw InputError("initial population: one choice per slot needed");
        const std::uint32_t n = batch.shape().chromosomes;
        initial_population(as_cpu(batch), [&](std::uint32_t p, std::uint32_t c) { return chosen[std::size_t(p) * n + c]; },
                           true);
        slots_to_chromosome_major(batch.shape(), batch.layout(), as_cpu(batch).costs, costs);
    }

    bool breeds_apart_from_host() const override { return false; }

    // The whole breed, on the calling thread and the pool: nothing is left for complete_breed.
    void submit_breed(Batch& batch, std::uint32_t, std::uint32_t generation, std::span<const ChildRecord> children,
                      std::span<float> child_costs) override {
        const TimedOp timed(ops_, Op::breed);
        CpuBatch& cpu = own<CpuBatch>(batch);
        check_ga_parameters(batch, cpu.ga);
        const std::vector<BredPair> pairs = pair_siblings(children);
        const std::vector<LaneGroup> groups = lane_groups(pairs);
        pool_.parallel_for(groups.size(), [&](std::uint64_t begin, std::uint64_t end) {
            float pair_costs[2 * cpu_lanes::kCpuLanes];
            for (std::uint64_t i = begin; i < end; ++i) {
                const LaneGroup& group = groups[i];
                const BredPair* first = pairs.data() + group.first;
                if (i + 1 < end) {
                    const LaneGroup& next = groups[i + 1];
                    cpu.kernels.prefetch_rows(view_of(cpu, next.population), pairs.data() + next.first, next.count);
                }
                cpu.kernels.breed_pairs(view_of(cpu, group.population), draws_of(cpu, group.population, generation),
                                       first, group.count, pair_costs);
                for (std::uint32_t k = 0; k < group.count; ++k) {
                    const TileLayout& layout = batch.layout();
                    if (first[k].write_first) cpu.costs[layout.slot(group.population, first[k].first_child)] = pair_costs[2 * k];
                    if (first[k].write_second) cpu.costs[layout.slot(group.population, first[k].second_child)] = pair_costs[2 * k + 1];
                }
            }
        });
        for (std::size_t i = 0; i < children.size(); ++i) {
            child_costs[i] = cpu.costs[batch.layout().slot(children[i].population, children[i].chromosome)];
        }
    }
    void complete_breed(Batch&, std::uint32_t) override {}

    void migrate(Batch& batch, std::span<const Migration> migrations) override {
        const TimedOp timed(ops_, Op::migrate);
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
        const TimedOp timed(ops_, Op::migrate);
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
        const TimedOp timed(ops_, Op::transfer);
        const CpuBatch& cpu = as_cpu(batch);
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
    // Each chromosome of the named populations costed into its slot of cpu.costs.
    void cost_populations(CpuBatch& cpu, std::span<const std::uint32_t> populations) {
        const std::vector<LaneGroup> groups = lane_groups(populations, cpu.shape().chromosomes);
        pool_.parallel_for(groups.size(), [&](std::uint64_t begin, std::uint64_t end) {
            for (std::uint64_t i = begin; i < end; ++i) {
                const LaneGroup& group = groups[i];
                cpu.kernels.chromosome_costs(view_of(cpu, group.population), group.first, group.count,
                                            cpu.costs.data() + cpu.layout().slot(group.population, group.first));
            }
        });
    }

    CpuBatch& as_cpu(Batch& batch) const {
        batch.check_no_breed_in_flight("cpu backend");
        return own<CpuBatch>(batch);
    }
    const CpuBatch& as_cpu(const Batch& batch) const {
        batch.check_no_breed_in_flight("cpu backend");
        return own<CpuBatch>(batch);
    }

    template <typename CandidateOf>
    void initial_population(CpuBatch& batch, CandidateOf candidate_of, bool write) {
        const std::vector<LaneGroup> groups = lane_groups(every_population(batch), batch.shape().chromosomes);
        pool_.parallel_for(groups.size(), [&](std::uint64_t begin, std::uint64_t end) {
            std::uint32_t candidates[cpu_lanes::kCpuLanes];
            std::uint32_t slots[cpu_lanes::kCpuLanes];
            for (std::uint64_t i = begin; i < end; ++i) {
                const LaneGroup& group = groups[i];
                for (std::uint32_t k = 0; k < group.count; ++k) {
                    candidates[k] = candidate_of(group.population, group.first + k);
                    slots[k] = group.first + k;
                }
                batch.kernels.initial_candidates(view_of(batch, group.population), draws_of(batch, group.population, 0),
                                              candidates, slots, group.count, write,
                                              batch.costs.data() + batch.layout().slot(group.population, group.first));
            }
        });
    }

    ThreadPool pool_;
    OpRecorder ops_{"host timer", {}};
};

}  // namespace

std::unique_ptr<Backend> make_cpu_backend(unsigned threads) { return std::make_unique<CpuBackend>(threads); }

}  // namespace pe
