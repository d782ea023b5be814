// The paper's GA controller (section 4) as a batched engine: every population of every setting and trial (and,
// in the clustered layout, every frame cluster) evolves in one batch. Mating, mutation and costs run in the
// backend; sorting, natural selection and pairing run on the host over all cores.
#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "../backend.hpp"
#include "islands.hpp"
#include "pairing.hpp"
#include "../motion/reference.hpp"

namespace pe::ga {

struct Problem;

using Mating = pe::Mating;
Mating parse_mating(const std::string& name);
std::string to_string(Mating mating);

// Clustered: the paper's layout, one population per frame, each chromosome the T increments of its frame.
// Whole motion: one population, each chromosome all F x T increments.
enum class Layout { clustered, whole_motion };
Layout parse_layout(const std::string& name);
std::string to_string(Layout layout);

// What a cluster (clustered layout) starts from. Learned: the pose its run's best chromosomes reach through the
// cluster before it, moved after every generation (the paper's chaining, which drifts only as far as its costs
// show). Original: the original pose of the frame before it, fixed, so residuals add up unseen.
enum class Chaining { learned, original };
Chaining parse_chaining(const std::string& name);
std::string to_string(Chaining chaining);

// One cell of the paper's tables.
struct Setting {
    Pairing pairing = Pairing::random;
    Mating mating = Mating::blend;
};

struct Config {
    std::uint32_t population = 320;         // N
    double keep_fraction = 0.5;             // natural selection keeps the best round(keep * N)
    std::uint32_t oversample = 2;           // the first population is the best N of oversample x N
    std::vector<Setting> settings = std::vector<Setting>(1);   // one default Setting
    std::uint32_t trials = 1;               // independent runs of every setting
    float blend_rate = -1.0f;               // b of Eq. 3 in [0, 1]; negative: drawn per gene
    double mutation_rate = 0.05;
    std::uint32_t tournament_size = 2;
    double acceptable_cost = 1.5;           // AC: a population stops once its best cost is below it; 0: never
                                            // (1.5 is the walk's, the paper's: set 0 or a problem's own)
    std::uint32_t max_generations = 100;    // MI
    Layout layout = Layout::clustered;
    Chaining chaining = Chaining::original;   // the clustered layout's; the main job (popengine learn) learns it
    CostKind cost = CostKind::mean_absolute;
    std::uint64_t seed = 1;
    // After every generation, read each population's best chromosome back to follow the trials' motion error
    // (the paper's Figure 8). Off for batched experiments: it costs a download of G floats per population.
    bool follow_motion_error = false;
    // Checkpoints (ga/checkpoint.hpp): with a path, the state is written after every checkpoint_every-th
    // generation and after the last one; resume_from continues the run a checkpoint holds, which must come from
    // the same config (max_generations may grow) and reference.
    std::string checkpoint_path;
    std::uint32_t checkpoint_every = 10;
    std::string resume_from;
    // The island model (ga/islands.hpp): every problem (setting, trial, cluster) evolves as `islands.islands`
    // populations that exchange migrants. With an exchange, this process holds its share of each problem's
    // islands (islands / ranks of them) and the other ranks the rest.
    IslandConfig islands;
    MigrantExchange* exchange = nullptr;

    std::uint32_t kept() const;             // Nk
    std::uint32_t children() const { return population - kept(); }
    // Islands of each problem in this process.
    std::uint32_t local_islands() const { return exchange ? islands.islands / exchange->ranks() : islands.islands; }
    // Throws InputError naming the first impossible value.
    void validate() const;
};

struct PopulationResult {
    std::uint32_t generations = 0;          // bred before stopping (the paper's "steps")
    float best_cost = 0;
    std::vector<float> best_cost_curve;     // after the initial population, then after each generation
};

// A trial: one population (whole motion) or the F cluster populations of one run (clustered); with islands,
// the best island of each.
struct TrialResult {
    Setting setting;
    std::uint32_t trial = 0;
    std::uint32_t steps = 0;                // clustered: the generations of its slowest cluster
    float cost = 0;                         // the best cost (clustered: the mean of its clusters' best costs)
    std::vector<float> cost_curve;          // the same, after the initial population and each generation
    std::vector<float> best_genes;          // its best chromosome (clustered: its clusters' best, one after another)
    motion::Reference learned;              // the walk: the best chromosomes' motion, increments summed from the start pose
    float motion_error = 0;                 // the walk: mean |learned - original| over every frame and transform
    std::vector<float> motion_error_curve;  // Config::follow_motion_error: the same after initial + each generation
};

struct Result {
    std::vector<TrialResult> trials;        // setting-major, then trial
    std::vector<PopulationResult> populations;
    std::uint64_t evaluations = 0;          // chromosomes generated and costed
    std::uint64_t migrants_moved = 0;       // between islands of this process, device to device
    std::uint64_t migrants_sent = 0;        // to islands of other processes
    std::uint64_t migrants_received = 0;
    std::uint64_t bytes_to_backend = 0;     // child records sent over the run
    std::uint64_t bytes_from_backend = 0;   // costs read back over the run
    double seconds = 0;                     // the whole run, set-up included
    std::string backend;
};

// A setting's trials averaged: the numbers of the paper's Tables 2 and 3.
struct SettingSummary {
    Setting setting;
    double steps = 0;
    double cost = 0;
    double motion_error = 0;
    std::vector<double> cost_curve;   // the trials' cost curves averaged (a finished trial holds its last value)
};
std::vector<SettingSummary> summarize(const Result& result, const Config& config);

// Called after the initial population and after each generation: (generation, populations still running).
using Progress = std::function<void(std::uint32_t, std::uint32_t)>;

// A whole run: ga::Engine (ga/engine.hpp) stepped until it is done, on the walk or on another problem
// (ga/problem.hpp).
Result run(Backend& backend, const motion::Reference& reference, const Config& config, const Progress& progress = {});
Result run(Backend& backend, const Problem& problem, const Config& config, const Progress& progress = {});

// The targets the layout measures chromosomes against: clustered, the row of frame f starts from the original
// pose of frame f - 1 (the start pose for f = 0) and compares with frame f; whole motion, one row from the start
// pose. Learned chaining gives every run its own F rows (row run x F + f), whose bases the engine then moves.
Targets targets_for(const motion::Reference& reference, Layout layout, CostKind cost, std::uint32_t runs,
                    std::uint32_t islands = 1, Chaining chaining = Chaining::original);

}  // namespace pe::ga
