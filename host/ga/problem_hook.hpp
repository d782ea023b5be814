// What a problem adds to ga::Engine's generation loop beyond breeding, and what the engine runs on. The walk's
// hook (ga/walk.hpp) moves the clustered walk's bases by learned chaining and follows its motion error; another
// problem (ga/problem.hpp) has none, so the engine itself knows nothing of motions.
#pragma once
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "../backend.hpp"
#include "checkpoint.hpp"
#include "ga.hpp"
#include "problem.hpp"

namespace pe::ga {

// The engine's populations as a hook may read, re-cost and re-rank them.
struct Populations {
    Backend& backend;
    Batch& batch;
    std::vector<PopulationState>& states;
    std::uint32_t islands;   // of each problem (setting, trial, cluster), consecutive in `states`
    Result& totals;          // the counters a hook's evaluations and traffic add to
};

class ProblemHook {
public:
    virtual ~ProblemHook() = default;
    // The values a checkpoint holds in Checkpoint::bases for this run (check_resumable).
    virtual std::size_t stored_bases() const = 0;
    // After the populations are ranked: the initial ones, and every generation's once bred and migrated. Returns
    // the populations it re-costed (and ranked again).
    virtual std::vector<bool> after_ranking(Populations& populations) = 0;
    // Its state into a checkpoint being written, and back from one being resumed (after the batch is made).
    virtual void save(const Batch& batch, Checkpoint& checkpoint) const = 0;
    virtual void restore(Populations& populations, Checkpoint& checkpoint) = 0;
    // Fills in what the trials learnt; `best`: every problem's best chromosome, [problem][gene].
    virtual void finish(const std::vector<float>& best, std::vector<TrialResult>& trials) const = 0;
};

// What the engine runs on: the batch's targets and what follows from the problem.
struct Definition {
    Targets targets;
    std::uint32_t clusters = 1;           // populations of a run
    std::vector<float> gene_ranges;       // per transformation (Targets::transforms)
    std::uint64_t fingerprint = 0;
    std::unique_ptr<ProblemHook> hook;    // none for a problem without one
    Problem::HostCost host_cost;          // a problem's cost on the host (ga/problem.hpp), if it has one
    std::string name;                     // that problem's
};

}  // namespace pe::ga
