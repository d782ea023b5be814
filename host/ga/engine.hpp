// The GA as an engine a caller drives generation by generation: ga::run is a loop over it, and a library user
// can step, migrate, checkpoint and read results between generations.
//
// A batch holds P = settings x trials x clusters x islands populations of N chromosomes of G genes (clustered:
// clusters = F frames, G = T transformations; whole motion: clusters = 1, G = F x T). Population p is island
// p % islands of problem p / islands; problem q is cluster q % clusters of run (setting, trial) q / clusters.
//
// Construction (start):
//     validate the config and reference; refuse a checkpoint that cannot be resumed
//     m_t = the largest |increment| of channel t                   genes of t are drawn uniform in [-m_t, m_t)
//         (another problem, ga/problem.hpp: its gene range m; P = settings x trials x islands, G its length)
//     for each population p:                                         (or: restore genes, costs and curves)
//         draw oversample x N candidates, cost them, keep the best N  (ties: the lower candidate index)
//         a host cost (ga/problem.hpp; oversample = 1): the N downloaded and costed again on the host
//         sort the N by cost (ties: the lower slot)
//     the walk's hook (ga/walk.hpp; another problem has none):
//         chain()                                                   learned chaining only, see below
//         with follow_motion_error: record every trial's motion error from its problems' best islands
//     record every population's best cost
//
// One generation g = step(), g = 1 .. MI:
//     for each population p still running:                          (all of them at once, threaded / on device;
//                                                                   Vulkan on a GPU: two halves, the host
//                                                                   pairing and ranking one while the device
//                                                                   breeds the other; on a CPU device one)
//         Nk = round(keep x N) survivors: the best Nk of the sorted order; the other N - Nk slots take children
//         pairs = choose_pairs(pairing, survivors' costs, ceil((N - Nk) / 2), tournament size,
//                              Philox(seed, stream p, g, PURPOSE_PAIRING))
//         child j of pair j / 2 (j even: father first; j odd: the roles swapped) over slot order[Nk + j]:
//             genes   = mating(father, mother)  two-point crossover (the segment between two distinct cuts
//                                               of 1 .. G - 1 swapped) | uniform crossover |
//                                               blend b x father + (1 - b) x mother, b fixed or per gene in [0, 1)
//             mutate: each gene with probability mutation_rate is redrawn uniform in [-m_t, m_t)
//             cost    = mean |base + running sum of genes - original| (or RMSE) over its G genes
//                       (base: the start pose, clustered the cluster's base; another problem: its kernel's
//                       cost, kernels/problems/)
//         a host cost: every running population's children downloaded and costed again on the host, in one call
//         (on Vulkan one half: the call waits for every child anyway)
//         sort by cost (ties: the lower slot)
//     if islands > 1, the topology has links and g % period == 0:   migrate()
//     the walk's hook:
//         chain()                                                   learned chaining only
//         with follow_motion_error: record every trial's motion error from its problems' best islands
//     for each population that ran or was re-costed: record its best cost; it stops once best < AC or g = MI
//         (a stopped population whose base moved is judged again: above AC it breeds again, until MI)
//     with a checkpoint path: write a checkpoint when g % checkpoint_every == 0, g = MI or nothing runs
//
// chain(), the clustered walk with Chaining::learned (original: cluster f's base is the original pose of
// frame f - 1, fixed; whole motion: the start pose):
//     repeat at most clusters + 1 times:
//         best = the best chromosome of every problem's best island, by current costs  (downloaded, G floats each)
//         for each run: pose = start; for f = 0 .. F - 1: base of (run, f) = pose; pose += best of (run, f)
//         no base changed (bit for bit): stop
//         upload the changed rows; re-cost the populations whose base changed on the backend (genes stay
//         there; N costs each come back); re-sort them
//     A re-sort can change a best chromosome, and so the bases after it; cluster 0's base never moves, so pass k
//     fixes the bases through k and clusters + 1 passes reach the fixed point: after every generation each
//     base is the chained best pose, and a cluster's cost is its share of the learnt motion's error (with mean
//     absolute costs, a trial's cost = its motion error). The price: the populations whose base moved,
//     re-costed once a pass (the main job: ~3 passes a generation). A checkpoint holds the bases; a resumed
//     run puts them back.
//
// Parameters (Config, ga.hpp) and their ranges:
//     N population                  >= 4
//     keep                          (0, 1), with 2 <= round(keep x N) < N
//     oversample                    >= 1
//     pairing                       top-bottom, random, rank-weighted, cost-weighted, tournament
//     mating                        crossover (two-point), uniform, blend
//     blend_rate b                  [0, 1], or negative: drawn per gene
//     mutation_rate                 [0, 1]
//     tournament_size               [1, round(keep x N)]
//     AC acceptable_cost            a population stops once its best cost is below it (0: never)
//     MI max_generations            >= 1
//     chaining                      learned | original (the clustered walk's cluster bases, see chain())
//     trials                        >= 1
//     islands, topology (ring | fully connected | none), replacement (worst | random), period >= 1,
//     migrants k >= 1 with every island's arrivals at most N / 2
//     seed                          any 64-bit value; the same seed gives the same run on the same backend
#pragma once
#include <chrono>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "../backend.hpp"
#include "checkpoint.hpp"
#include "ga.hpp"
#include "problem.hpp"
#include "problem_hook.hpp"
#include "../motion/reference.hpp"

namespace pe {
class ThreadPool;
}

namespace pe::ga {

class Engine {
public:
    // Validates the config and reference (InputError naming the problem), then creates the batch and makes the
    // initial population, or continues the run Config::resume_from holds.
    Engine(Backend& backend, const motion::Reference& reference, const Config& config);
    // The same for another problem (ga/problem.hpp): one population per setting, trial and island; the layout,
    // cost and motion error of the config are the walk's and do not apply.
    Engine(Backend& backend, const Problem& problem, const Config& config);

    // The last generation bred: 0 after the initial population, the checkpoint's after a resume.
    std::uint32_t generation() const { return generation_; }
    // Populations that still breed.
    std::uint32_t running() const;
    // Nothing more to breed: generation MI reached, or every population stopped (in one process; ranks of an MPI
    // job step on to MI, since their peers wait for their migrants).
    bool done() const;

    // Breeds generation generation() + 1, as the pseudo-code in this file's head says.
    void step();
    // One migration step between every problem's islands at the current generation; step() calls it every
    // period-th generation. Every island takes part, stopped or not, so that all processes agree on the links.
    void migrate();
    // Writes the run's state after the current generation to `path` (ga/checkpoint.hpp).
    void checkpoint(const std::string& path) const;
    // The trials as they stand: the learnt motions need one download of each problem's best chromosome.
    Result result() const;
    // The batch's populations, P (this file's head says which is which).
    std::uint32_t populations() const;
    // Population p's chromosomes in slot order, for a caller's own look at them (the Python module's): genes
    // [chromosome][gene], one download of N x G floats, and their costs. InputError for p >= populations().
    struct Chromosomes {
        std::vector<float> genes;
        std::vector<float> costs;
    };
    Chromosomes population(std::uint32_t p) const;

private:
    struct MigrationPlan;
    Engine(Backend& backend, const Config& config, Definition definition);

    const Setting& setting_of(std::uint32_t population) const;
    std::uint32_t stream_of(std::uint32_t population) const;
    void set_parameters(const std::vector<float>& gene_ranges);
    void start();
    void resume(Checkpoint checkpoint);
    std::vector<std::uint32_t> running_populations() const;
    void breed(const std::vector<std::uint32_t>& running);
    void cost_on_host(std::vector<float> genes, std::span<float> costs);
    void refuse_after_failed_cost(const char* call) const;
    void take_children(const std::vector<std::uint32_t>& running, std::size_t r, ThreadPool* sort_pool);
    void pair(const std::vector<std::uint32_t>& running, std::size_t begin, std::size_t end);
    MigrationPlan plan_migration() const;
    void receive_migrants(std::vector<std::pair<std::uint32_t, IslandStep::Arrival>> arrivals,
                          std::vector<MigrantPacket> outgoing, std::vector<std::pair<std::uint64_t, float>>& new_costs);
    Populations view();
    std::vector<bool> after_ranking();
    void record_best_of(const std::vector<bool>& changed);
    bool checkpoint_due() const;
    TrialResult trial_result(std::uint32_t run, const std::vector<std::uint32_t>& representative) const;

    Backend& backend_;
    std::unique_ptr<ProblemHook> hook_;   // the walk's (ga/walk.hpp); none for another problem
    const Config config_;
    const std::chrono::steady_clock::time_point started_;
    std::uint32_t runs_ = 0;            // settings x trials
    std::uint32_t clusters_ = 0;        // populations of a run: F clustered, 1 whole motion
    std::uint32_t islands_ = 0;         // islands of each problem in this process
    std::uint32_t first_island_ = 0;    // the global index of this process's first island
    std::uint64_t fingerprint_ = 0;
    Problem::HostCost host_cost_;      // a problem's cost on the host, if it has one (ga/problem.hpp)
    std::string problem_name_;
    bool failed_ = false;              // the host cost threw or gave NaN: genes and costs disagree
    std::unique_ptr<Batch> batch_;
    std::uint32_t generation_ = 0;
    std::vector<PopulationState> states_;
    Result totals_;                     // the counters and the backend's name; trials filled by result()
    std::vector<ChildRecord> children_;   // this generation's, reused
    std::vector<float> child_costs_;
};

}  // namespace pe::ga
