#include "walk.hpp"

#include <cmath>
#include <cstring>
#include <numeric>

#include "../errors.hpp"
#include "ranking.hpp"
#include "run_size.hpp"
#include "../thread_pool.hpp"

namespace pe::ga {
namespace {

// The learnt motion of every run from its problems' best chromosomes, and its mean absolute error: the
// increments summed from the start pose, cluster after cluster.
struct LearntMotions {
    std::vector<motion::Reference> motions;
    std::vector<float> errors;
};

LearntMotions learnt_motions(const motion::Reference& reference, const std::vector<float>& genes,
                             std::uint32_t clusters, std::uint32_t g_count) {
    const std::uint32_t t_count = reference.transforms();
    const auto runs = std::uint32_t(genes.size() / (std::size_t(clusters) * g_count));
    LearntMotions learnt{std::vector<motion::Reference>(runs, reference), std::vector<float>(runs, 0.0f)};
    for (std::uint32_t run = 0; run < runs; ++run) {
        std::vector<float> pose = reference.start;
        for (std::uint32_t k = 0; k < clusters; ++k) {
            const float* chromosome = genes.data() + std::size_t(run * clusters + k) * g_count;
            for (std::uint32_t g = 0; g < g_count; ++g) {
                const std::uint32_t t = g % t_count;
                pose[t] += chromosome[g];
                learnt.motions[run].values[std::size_t(k + g / t_count) * t_count + t] = pose[t];
            }
        }
        double error = 0;
        for (std::size_t i = 0; i < reference.values.size(); ++i) {
            error += std::abs(learnt.motions[run].values[i] - reference.values[i]);
        }
        learnt.errors[run] = float(error / double(reference.values.size()));
    }
    return learnt;
}

// Per transformation, the largest |increment| of its channel: the range m_t of its initial and mutated genes, so
// that translations (file units) and rotations (degrees) each mutate on their own scale. A channel that does not
// move takes the largest of all.
std::vector<float> gene_ranges_of(const motion::Reference& reference) {
    if (reference.frames == 0 || reference.transforms() == 0) throw InputError("ga: the reference has no frames");
    const float largest = reference.largest_increment();
    if (!(largest > 0.0f)) throw InputError("ga: the reference does not move (its largest increment is 0)");
    std::vector<float> ranges;
    for (std::uint32_t t = 0; t < reference.transforms(); ++t) {
        const float range = reference.largest_increment(t);
        ranges.push_back(range > 0.0f ? range : largest);
    }
    return ranges;
}

// The walk's hook: learned chaining (the clustered layout with Chaining::learned) and, with
// Config::follow_motion_error, every trial's motion error after each generation.
class WalkHook final : public ProblemHook {
public:
    WalkHook(const motion::Reference& reference, const Config& config, std::uint32_t clusters, std::uint32_t genes)
        : reference_(reference), runs_(std::uint32_t(config.settings.size() * config.trials)), clusters_(clusters),
          genes_(genes), chains_learned_(config.layout == Layout::clustered && config.chaining == Chaining::learned),
          follows_motion_(config.follow_motion_error), motion_error_curves_(runs_) {}

    // Learned chaining stores one base (T = G values) per cluster of every run.
    std::size_t stored_bases() const override { return chains_learned_ ? std::size_t(runs_) * clusters_ * genes_ : 0; }

    std::vector<bool> after_ranking(Populations& populations) override {
        std::vector<float> best;
        std::vector<bool> recosted = chain(populations, best);
        follow_motion(populations, best);
        return recosted;
    }

    void save(const Batch& batch, Checkpoint& checkpoint) const override {
        checkpoint.motion_error_curves = motion_error_curves_;
        if (chains_learned_) checkpoint.bases = bases(batch.targets());
    }

    void restore(Populations& populations, Checkpoint& checkpoint) override {
        motion_error_curves_ = std::move(checkpoint.motion_error_curves);
        if (chains_learned_) restore_bases(populations, checkpoint.bases);
    }

    void finish(const std::vector<float>& best, std::vector<TrialResult>& trials) const override {
        LearntMotions learnt = learnt_motions(reference_, best, clusters_, genes_);
        for (std::uint32_t run = 0; run < runs_; ++run) {
            trials[run].learned = std::move(learnt.motions[run]);
            trials[run].motion_error = learnt.errors[run];
            trials[run].motion_error_curve = motion_error_curves_[run];
        }
    }

private:
    std::vector<bool> chain(Populations& populations, std::vector<float>& best);
    std::vector<std::uint32_t> move_bases(Populations& populations, const std::vector<float>& best);
    static void set_bases(Populations& populations, const std::vector<std::uint32_t>& rows, const std::vector<float>& poses);
    static std::vector<float> bases(const Targets& targets);
    static void restore_bases(Populations& populations, const std::vector<float>& bases);
    void follow_motion(Populations& populations, const std::vector<float>& best);

    const motion::Reference reference_;
    const std::uint32_t runs_;       // settings x trials
    const std::uint32_t clusters_;   // populations of a run: F clustered, 1 whole motion
    const std::uint32_t genes_;      // G
    const bool chains_learned_;
    const bool follows_motion_;
    std::vector<std::vector<float>> motion_error_curves_;   // per run
};

// Learned chaining (engine.hpp's chain()): moves the bases to the chained best pose, re-costs the populations
// whose base moved on the backend and re-ranks them, until no base moves (at most clusters + 1 passes). Each
// pass moves best chromosomes (problems x G floats) and the re-costed populations' costs (N floats each) to the
// host and the moved rows (T + G floats and an index each) to the backend. Returns the populations that were
// re-costed, and in `best` the best chromosomes the bases were chained from (empty where it did not chain).
std::vector<bool> WalkHook::chain(Populations& populations, std::vector<float>& best) {
    std::vector<PopulationState>& states = populations.states;
    std::vector<bool> recosted(states.size(), false);
    best.clear();
    if (!chains_learned_) return recosted;
    const std::uint32_t n = populations.batch.shape().chromosomes;
    const Targets& targets = populations.batch.targets();
    Result& totals = populations.totals;
    for (std::uint32_t pass = 0; pass <= clusters_; ++pass) {
        best = best_chromosomes(populations.backend, populations.batch, states, populations.islands);
        totals.bytes_from_backend += std::uint64_t(runs_) * clusters_ * genes_ * 4;
        const std::vector<std::uint32_t> moved = move_bases(populations, best);
        if (moved.empty()) break;
        best.clear();   // the re-sort below may change them
        totals.bytes_to_backend += moved.size() * (std::uint64_t(targets.row_stride()) + 1) * 4;
        std::vector<bool> row_moved(targets.row_count(), false);
        for (std::uint32_t row : moved) row_moved[row] = true;
        std::vector<std::uint32_t> affected;
        for (std::uint32_t p = 0; p < states.size(); ++p)
            if (row_moved[targets.row_of_population[p]]) affected.push_back(p);
        std::vector<float> costs(affected.size() * std::size_t(n));
        populations.backend.evaluate_populations(populations.batch, affected, costs);
        totals.evaluations += costs.size();
        totals.bytes_from_backend += costs.size() * 4;
        for_each_population(populations.backend.threads(), affected.size(), [&](std::size_t i, ThreadPool* pool) {
            PopulationState& state = states[affected[i]];
            std::copy_n(costs.begin() + std::ptrdiff_t(i) * n, n, state.costs.begin());
            rank(state, pool);
        });
        for (std::uint32_t p : affected) recosted[p] = true;
    }
    return recosted;
}

// Sets every run's cluster bases (row run x clusters + k) to the start pose plus the best increments of its
// clusters 0 .. k - 1 (`best`, [row][gene]), summed as learnt_motions sums them; returns the rows that changed
// (bit for bit).
std::vector<std::uint32_t> WalkHook::move_bases(Populations& populations, const std::vector<float>& best) {
    const Targets& targets = populations.batch.targets();
    const std::uint32_t t_count = targets.transforms;
    const std::uint32_t stride = targets.row_stride();
    std::vector<std::uint32_t> moved;
    std::vector<float> poses;
    for (std::uint32_t run = 0; run < runs_; ++run) {
        std::vector<float> pose = reference_.start;
        for (std::uint32_t k = 0; k < clusters_; ++k) {
            const std::uint32_t row = run * clusters_ + k;
            const float* current = targets.rows.data() + std::size_t(row) * stride;
            if (std::memcmp(current, pose.data(), t_count * sizeof(float)) != 0) {
                moved.push_back(row);
                poses.insert(poses.end(), pose.begin(), pose.end());
            }
            const float* chromosome = best.data() + std::size_t(row) * t_count;   // clustered: G = T
            for (std::uint32_t t = 0; t < t_count; ++t) pose[t] += chromosome[t];
        }
    }
    if (!moved.empty()) set_bases(populations, moved, poses);
    return moved;
}

// The named rows' bases set to `poses` ([i][transform]), on the host and the backend; their originals stay.
void WalkHook::set_bases(Populations& populations, const std::vector<std::uint32_t>& rows, const std::vector<float>& poses) {
    const Targets& targets = populations.batch.targets();
    const std::uint32_t t_count = targets.transforms;
    std::vector<float> values;
    for (std::size_t i = 0; i < rows.size(); ++i) {
        const float* current = targets.rows.data() + std::size_t(rows[i]) * targets.row_stride();
        values.insert(values.end(), poses.begin() + std::ptrdiff_t(i * t_count), poses.begin() + std::ptrdiff_t((i + 1) * t_count));
        values.insert(values.end(), current + t_count, current + targets.row_stride());
    }
    populations.backend.set_target_rows(populations.batch, rows, values);
}

// Learned chaining: every cluster's base, [row][transform], as the backend's targets hold it.
std::vector<float> WalkHook::bases(const Targets& targets) {
    std::vector<float> bases;
    for (std::uint64_t row = 0; row < targets.row_count(); ++row) {
        const auto first = targets.rows.begin() + std::ptrdiff_t(row * targets.row_stride());
        bases.insert(bases.end(), first, first + targets.transforms);
    }
    return bases;
}

// Puts a checkpoint's bases back, every row's originals kept.
void WalkHook::restore_bases(Populations& populations, const std::vector<float>& bases) {
    std::vector<std::uint32_t> rows(populations.batch.targets().row_count());
    std::iota(rows.begin(), rows.end(), 0u);
    set_bases(populations, rows, bases);
}

// `best`: the current best chromosomes where chain() already downloaded them, else empty.
void WalkHook::follow_motion(Populations& populations, const std::vector<float>& best) {
    if (!follows_motion_) return;
    const LearntMotions learnt = learnt_motions(
        reference_,
        best.empty() ? best_chromosomes(populations.backend, populations.batch, populations.states, populations.islands) : best,
        clusters_, genes_);
    for (std::uint32_t r = 0; r < runs_; ++r) motion_error_curves_[r].push_back(learnt.errors[r]);
}

}  // namespace

Definition walk_definition(const Backend& backend, const motion::Reference& reference, const Config& config) {
    config.validate();
    check_walk_fits(backend, reference, config);
    Definition walk{{}, config.layout == Layout::clustered ? reference.frames : 1, gene_ranges_of(reference),
                    fingerprint(config, reference), nullptr};
    walk.targets = targets_for(reference, config.layout, config.cost, std::uint32_t(config.settings.size() * config.trials),
                               config.local_islands(), config.chaining);
    walk.hook = std::make_unique<WalkHook>(reference, config, walk.clusters, walk.targets.genes);
    return walk;
}

}  // namespace pe::ga
