// The one interface both backends implement. A Backend owns where genes live (host memory or a Vulkan device)
// and runs the kernels; everything above it (the GA and QL drivers, the CLI) is backend-agnostic.
#pragma once
#include <array>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "backend_ql.hpp"
#include "batch.hpp"

namespace pe {

class ThreadPool;

enum class BackendChoice { cpu, vulkan, automatic };
BackendChoice parse_backend_choice(const std::string& name);

// How a pair's children take their parents' genes: two-point crossover, uniform crossover or blending (Eq. 3).
enum class Mating { two_point, uniform, blend };
// The kernels' constant for `mating` (kernels/ga.h: MATING_*), as a backend hands it to them.
std::uint32_t kernel_mating(Mating mating);

// How the kernels of kernels/ga.h treat one population.
struct PopulationGaSettings {
    Mating mating = Mating::two_point;
    float blend_rate = -1.0f;            // b of Eq. 3; negative: b drawn uniformly in [0, 1) per gene
    std::uint32_t gene_range_table = 0;  // offset of its setting's ranges in GaParameters::gene_ranges
    std::uint32_t mutation_threshold = 0;   // mutation_threshold() of its setting's rate
    std::uint32_t random_stream = 0;     // names its random numbers: unique across every process of a run
};

struct GaParameters {
    std::uint64_t seed = 0;
    std::vector<PopulationGaSettings> populations;   // one per population
    // Per setting, Targets::transforms ranges m_t: initial and mutated genes i with i % transforms = t are uniform
    // in [-m_t, m_t).
    std::vector<float> gene_ranges;
};

// round(rate x 2^24): a gene mutates when its 24-bit decision word is below it (kernels/ga_ops.h ga_mutated),
// an integer so that every backend mutates the same genes; rates 0 and 1 are exact, others within 2^-25.
std::uint32_t mutation_threshold(double rate);

// One child of one generation: it overwrites slot `chromosome` of its population with the offspring of the
// survivors `father` and `mother`. Children 2i and 2i+1 of a population are siblings: the same pair, the same
// draws, the parents' roles swapped.
struct ChildRecord {
    std::uint32_t population;
    std::uint32_t chromosome;
    std::uint32_t father;
    std::uint32_t mother;
    std::uint32_t child_index;   // within its population this generation
};

// Siblings bred together: one read of the parents and one set of pair draws for both children (kernels/ga_ops.h).
struct BredPair {
    std::uint32_t population;
    std::uint32_t first_child;    // slot of child 2k, or of nothing when !write_first
    std::uint32_t second_child;   // slot of child 2k+1, or of nothing when !write_second
    std::uint32_t father;
    std::uint32_t mother;
    std::uint32_t index;          // k
    bool write_first;
    bool write_second;
};
// Children 2k and 2k+1 of the same parents, adjacent in `children`, become one pair; any other child a pair of
// its own with one child written. Order kept, so pairs stay grouped by ascending population.
std::vector<BredPair> pair_siblings(std::span<const ChildRecord> children);

// One chromosome copied over another, genes and cost: an island's migrant.
struct Migration {
    std::uint32_t from_population;
    std::uint32_t from_chromosome;
    std::uint32_t to_population;
    std::uint32_t to_chromosome;
};

// A batch's populations as they live in one backend.
class Batch {
public:
    Batch(const BatchShape& shape, Targets targets, std::uint32_t tile_width);
    virtual ~Batch() = default;
    const BatchShape& shape() const { return shape_; }
    const TileLayout& layout() const { return layout_; }
    const Targets& targets() const { return targets_; }
    // Throws InputError unless `costs` has one value per chromosome.
    void check_cost_span(std::span<const float> costs) const;
    // Overwrites the named rows of the host's targets with values [i][row float] (the backend's copy is the
    // backend's to update: Backend::set_target_rows); InputError for a row out of range or a size mismatch.
    void replace_target_rows(std::span<const std::uint32_t> rows, std::span<const float> values);
    // InputError naming `call` while a half of a breed is in flight (Backend::start_breed).
    void check_no_breed_in_flight(const char* call) const;

private:
    friend class Backend;   // keeps the halves in flight and the backend that made the batch
    std::uint64_t owner_ = 0;   // Backend::instance_ of the backend that made it
    std::string owner_name_;
    struct BreedInFlight {
        bool started = false;
        std::uint32_t generation = 0;
        std::optional<std::uint32_t> last_population;   // of its children, where it has any
    };
    std::array<BreedInFlight, 2> breeds_in_flight_{};

    BatchShape shape_;
    TileLayout layout_;
    Targets targets_;
};

// The limits that shape a backend's work, for callers that size batches to fit (tests, benchmarks). On the CPU
// backend only memory bounds anything: the others are the largest values their types hold.
struct BackendLimits {
    std::uint64_t max_binding_bytes = 0;      // one storage binding (Vulkan: maxStorageBufferRange)
    std::uint32_t max_workgroups = 0;         // of one dispatch (Vulkan: maxComputeWorkGroupCount[0])
    std::uint64_t binding_alignment = 0;      // of a binding's offset (Vulkan: minStorageBufferOffsetAlignment)
    std::uint64_t max_allocation_bytes = 0;   // one buffer (Vulkan: maxMemoryAllocationSize)
    std::uint64_t memory_bytes = 0;           // Vulkan: the largest device-local heap; CPU: available host memory
};

// The backend ops timed by Backend::op_times(). init: score_initial_candidates and write_initial_population;
// migrate: migrate and write_chromosomes (migrants, from this process or another); transfer: write_genes,
// read_genes, read_chromosomes and set_target_rows. Each public call is one call of its op; calls a backend
// makes to its own ops inside another op count only as the outer op.
enum class Op { init, breed, evaluate, migrate, transfer };
inline constexpr std::size_t kOpCount = 5;
constexpr const char* to_string(Op op) {
    constexpr const char* names[kOpCount] = {"init", "breed", "evaluate", "migrate", "transfer"};
    return names[static_cast<std::size_t>(op)];
}

struct OpTime {
    std::uint64_t calls = 0;
    double seconds = 0;        // on the backend's op clock (OpTimes::clock)
    double host_seconds = 0;   // host wall time inside the calls: the op clock's share plus the host's own work
};

// Cumulative over the backend's life (a backend that runs one GA reports that run): callers timing one of
// several runs subtract the times taken before it.
struct OpTimes {
    // "device timestamps" (Vulkan: vkCmdWriteTimestamp around each submission, device execution only) or
    // "host timer" (the CPU backend; Vulkan where the compute queue family has no timestamps, which it says).
    std::string clock;
    std::array<OpTime, kOpCount> ops{};
    const OpTime& operator[](Op op) const { return ops[static_cast<std::size_t>(op)]; }
    OpTime& operator[](Op op) { return ops[static_cast<std::size_t>(op)]; }
};

class Backend {
public:
    Backend();
    virtual ~Backend() = default;
    virtual std::string name() const = 0;                 // "cpu" or "vulkan"
    virtual std::string device_description() const = 0;  // what runs the kernels
    // Every core, for host-side work (sorting, pairing) and, on the CPU backend, for the kernels.
    virtual ThreadPool& threads() = 0;
    // What bounds the work this backend takes at once.
    virtual BackendLimits limits() const = 0;

    // Checks the shape and targets, and that the batch fits this backend's memory, before allocating. The batch
    // takes calls from this backend only (InputError from any other).
    std::unique_ptr<Batch> create_batch(const BatchShape& shape, Targets targets);
    // Genes in chromosome-major order: [population][chromosome][gene].
    virtual void write_genes(Batch& batch, std::span<const float> genes) = 0;
    virtual std::vector<float> read_genes(const Batch& batch) = 0;
    // The cost of every chromosome, [population][chromosome].
    virtual void evaluate(Batch& batch, std::span<float> costs) = 0;
    // The cost of every chromosome of the named populations (ascending, distinct), [i][chromosome]: the re-cost
    // of the populations whose targets row moved (learned chaining), where evaluate() would cost them all.
    virtual void evaluate_populations(Batch& batch, std::span<const std::uint32_t> populations,
                                      std::span<float> costs) = 0;
    // Replaces the named targets rows with values [i][row float], the host's and the backend's copy (the GA's
    // learned chaining moves cluster base poses between generations); genes and costs are left as they are, so a
    // caller re-costs with evaluate().
    virtual void set_target_rows(Batch& batch, std::span<const std::uint32_t> rows, std::span<const float> values) = 0;

    // The GA (kernels/ga.h). Genes stay in the backend for the whole run: only costs and records cross.
    virtual void set_ga_parameters(Batch& batch, const GaParameters& parameters) = 0;
    // Costs [population][chromosome] of initial candidate round * N + chromosome, generated, not stored.
    virtual void score_initial_candidates(Batch& batch, std::uint32_t round, std::span<float> costs) = 0;
    // Fills slot c of population p with candidate chosen[p * N + c]; writes the costs [population][chromosome].
    virtual void write_initial_population(Batch& batch, std::span<const std::uint32_t> chosen,
                                          std::span<float> costs) = 0;
    // Makes, mutates and costs the children (grouped by ascending population); child_costs[i] is children[i]'s.
    void breed(Batch& batch, std::uint32_t generation, std::span<const ChildRecord> children,
               std::span<float> child_costs);
    // breed() in two halves, so that the host's work for one half overlaps the device's for the other:
    // start_breed(half) begins as breed() does and may return before the children are bred (Vulkan: submitted,
    // not waited for); finish_breed(half) waits and writes the costs into the span start_breed was given, which
    // must live until then. Half 0 starts when nothing is in flight; half 1 only while half 0 of the same
    // generation is, with populations after half 0's; each half finishes once, in either order. While a half is
    // in flight no other call may touch the batch (InputError). Results equal one breed() of both halves.
    void start_breed(Batch& batch, std::uint32_t half, std::uint32_t generation, std::span<const ChildRecord> children,
                     std::span<float> child_costs);
    void finish_breed(Batch& batch, std::uint32_t half);
    // True where breeding in two halves is worth its second submission: start_breed returns before the children
    // are bred and the device is not the host's own cores (Vulkan on a GPU; POPENGINE_VULKAN_OVERLAP=1 or 0
    // decides instead).
    virtual bool breeds_apart_from_host() const = 0;
    // Islands: copies every migration's source over its destination inside the backend, every source read
    // before any destination is written.
    virtual void migrate(Batch& batch, std::span<const Migration> migrations) = 0;
    // Overwrites the named chromosomes with genes [i][gene] and their costs: migrants from another process.
    virtual void write_chromosomes(Batch& batch, std::span<const std::pair<std::uint32_t, std::uint32_t>> which,
                                   std::span<const float> genes, std::span<const float> costs) = 0;
    // Genes of the named chromosomes, (population, chromosome) each: [i][gene].
    virtual std::vector<float> read_chromosomes(const Batch& batch,
                                                std::span<const std::pair<std::uint32_t, std::uint32_t>> which) = 0;

    // Philox4x32-10 blocks for counters (first[0] + i, first[1], first[2], first[3]), i < blocks, keyed by
    // (low, high) words of the seed: four words a block.
    virtual std::vector<std::uint32_t> philox_blocks(std::uint64_t seed, std::array<std::uint32_t, 4> first,
                                                     std::uint32_t blocks) = 0;

    // Calls and seconds of every op so far (OpTimes); timing adds no waits.
    virtual OpTimes op_times() const = 0;

    // Q-learning (kernels/ql.h, backend_ql.hpp): the learners of the batch kept in the backend for the schedule's
    // span, learning as the session's advance() asks. Throws ResourceError before any work where the batch does
    // not fit the device.
    virtual std::unique_ptr<QlSession> start_ql(const QlProblem& problem, const QlSchedule& schedule) = 0;
    // The schedule's span learned in one session and read back (the tables where kept).
    QlLearned learn_ql(const QlProblem& problem, const QlSchedule& schedule);

protected:
    // create_batch's work: the backend's own Batch type.
    virtual std::unique_ptr<Batch> make_batch(const BatchShape& shape, Targets targets) = 0;
    // `batch` as the backend's own type B, after checking that this backend made it (InputError naming whose it is).
    template <typename B>
    B& own(Batch& batch) const {
        check_owned(batch);
        return static_cast<B&>(batch);
    }
    template <typename B>
    const B& own(const Batch& batch) const {
        check_owned(batch);
        return static_cast<const B&>(batch);
    }
    // start_breed and finish_breed after their argument and order checks.
    virtual void submit_breed(Batch& batch, std::uint32_t half, std::uint32_t generation,
                              std::span<const ChildRecord> children, std::span<float> child_costs) = 0;
    virtual void complete_breed(Batch& batch, std::uint32_t half) = 0;

private:
    void check_owned(const Batch& batch) const;
    std::uint64_t instance_;   // names this backend among every backend the process made
};

// Argument checks both backends make before touching memory; each throws InputError naming the problem.
// check_children: every child in the batch, grouped by ascending population, its costs' span as long, each slot
// written once and none read as a parent by any child of the call (the kernels read parents while children are
// written, in parallel).
void check_ga_parameters(const Batch& batch, const GaParameters& parameters);
void check_children(const Batch& batch, std::span<const ChildRecord> children, std::span<const float> child_costs);
void check_chromosome(const Batch& batch, std::uint32_t population, std::uint32_t chromosome);
void check_populations(const Batch& batch, std::span<const std::uint32_t> populations, std::span<const float> costs);
void check_migrations(const Batch& batch, std::span<const Migration> migrations);
void check_written_chromosomes(const Batch& batch, std::span<const std::pair<std::uint32_t, std::uint32_t>> which,
                               std::span<const float> genes, std::span<const float> costs);

// Initial candidates round x N + c are named by 32-bit indices: InputError for a round whose indices would wrap.
void check_candidate_round(const Batch& batch, std::uint32_t round);

// Physical memory not in use now (0 where the system does not say).
std::uint64_t available_host_memory_bytes();
// ResourceError naming `what` where `bytes` more of host memory would leave less than the headroom free (a tenth
// of the available memory plus 256 MiB, for the rest of the process and the machine).
void check_host_memory(std::uint64_t bytes, const std::string& what);

// Bytes of backend memory a batch takes: genes, one cost per slot, targets.
std::uint64_t batch_bytes(const BatchShape& shape, const Targets& targets, std::uint32_t tile_width = 0);

struct BackendOptions {
    BackendChoice choice = BackendChoice::automatic;
    std::optional<std::uint32_t> device_index;   // Vulkan device, else the best one
    unsigned cpu_threads = 0;                    // 0: all hardware threads
};

std::unique_ptr<Backend> make_cpu_backend(unsigned threads);
std::unique_ptr<Backend> make_vulkan_backend(std::optional<std::uint32_t> device_index);
// `automatic` picks Vulkan only on a device that is not a CPU implementation (a GPU); elsewhere, lavapipe included,
// the CPU backend, saying why in one line on `notices`.
std::unique_ptr<Backend> make_backend(const BackendOptions& options, std::ostream& notices);

}  // namespace pe
