#include "engine.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "../errors.hpp"
#include "ranking.hpp"
#include "run_size.hpp"
#include "walk.hpp"
#include "../thread_pool.hpp"

namespace pe::ga {
namespace {

// The curve's entry g is generation g's best: a population re-costed after it stopped (learned chaining) holds
// its last best through the generations it sat out.
void record_best(PopulationState& state, const Config& config, std::uint32_t generation) {
    const float best = state.costs[state.order[0]];
    std::vector<float>& curve = state.result.best_cost_curve;
    state.result.best_cost = best;
    curve.resize(generation, curve.empty() ? best : curve.back());
    curve.push_back(best);
    state.running = still_running(state.result, config);
}

// A child record as the device receives it; its cost comes back as 4 bytes.
constexpr std::uint64_t kChildRecordBytes = 16;

Definition definition_of(const Backend& backend, const Problem& problem, const Config& config) {
    config.validate();
    problem.validate();
    check_problem_fits(backend, problem, config);
    if (config.follow_motion_error) throw InputError("ga: following the motion error needs the walk, not a problem");
    // The initial candidates are costed where they are drawn and never stored, so only kept ones can be re-costed.
    if (problem.host_cost && config.oversample != 1)
        throw InputError("ga: problem '" + problem.name + "' is costed on the host, which needs oversample = 1, got " +
                         std::to_string(config.oversample));
    Definition definition{{}, 1, {problem.gene_range}, fingerprint(config, problem), nullptr, problem.host_cost,
                          problem.name};
    Targets& targets = definition.targets;
    targets.problem = problem.kernels;
    targets.transforms = 1;
    targets.genes = problem.genes;
    // A storage buffer is never empty: a problem without data still gets one row of one float.
    targets.rows = problem.data.empty() ? std::vector<float>{0.0f} : problem.data;
    targets.row_floats = std::uint32_t(targets.rows.size());
    targets.row_of_population.assign(std::size_t(config.settings.size()) * config.trials * config.local_islands(), 0);
    return definition;
}

}  // namespace

// What one migration step moves, planned on the host before anything moves.
struct Engine::MigrationPlan {
    std::vector<Migration> moves;                                          // within this process
    std::vector<MigrantPacket> outgoing;                                   // to other processes, genes still missing
    std::vector<std::pair<std::uint32_t, std::uint32_t>> sources;         // the outgoing migrants, packet by packet
    std::vector<std::pair<std::uint32_t, IslandStep::Arrival>> arrivals;  // (problem, arrival) from other processes
};

Engine::Engine(Backend& backend, const motion::Reference& reference, const Config& config)
    : Engine(backend, config, walk_definition(backend, reference, config)) {}

Engine::Engine(Backend& backend, const Problem& problem, const Config& config)
    : Engine(backend, config, definition_of(backend, problem, config)) {}

Engine::Engine(Backend& backend, const Config& config, Definition definition)
    : backend_(backend), hook_(std::move(definition.hook)), config_(config), started_(std::chrono::steady_clock::now()) {
    runs_ = std::uint32_t(config_.settings.size() * config_.trials);
    clusters_ = definition.clusters;
    islands_ = config_.local_islands();
    first_island_ = config_.exchange ? config_.exchange->rank() * islands_ : 0;
    fingerprint_ = definition.fingerprint;
    host_cost_ = std::move(definition.host_cost);
    problem_name_ = std::move(definition.name);
    const BatchShape shape{runs_ * clusters_ * islands_, config_.population, definition.targets.genes};
    Checkpoint resumed;
    if (!config_.resume_from.empty()) {
        resumed = read_checkpoint(config_.resume_from);
        check_resumable(resumed, config_, fingerprint_, shape, runs_, hook_ ? hook_->stored_bases() : 0);
    }
    batch_ = backend_.create_batch(shape, std::move(definition.targets));
    set_parameters(definition.gene_ranges);
    totals_.backend = backend_.name();
    if (config_.resume_from.empty()) {
        start();
    } else {
        resume(std::move(resumed));
    }
}

const Setting& Engine::setting_of(std::uint32_t population) const {
    return config_.settings[population / islands_ / clusters_ / config_.trials];
}

// The population's index among every process's islands: what its random numbers are keyed by.
std::uint32_t Engine::stream_of(std::uint32_t population) const {
    return population / islands_ * config_.islands.islands + first_island_ + population % islands_;
}

void Engine::set_parameters(const std::vector<float>& gene_ranges) {
    GaParameters parameters;
    parameters.seed = config_.seed;
    parameters.gene_ranges = gene_ranges;
    for (std::uint32_t p = 0; p < batch_->shape().populations; ++p) {
        parameters.populations.push_back(
            {setting_of(p).mating, config_.blend_rate, 0, mutation_threshold(config_.mutation_rate), stream_of(p)});
    }
    backend_.set_ga_parameters(*batch_, parameters);
}

void Engine::start() {
    const BatchShape& shape = batch_->shape();
    const std::uint32_t n = shape.chromosomes;
    check_candidates_fit(shape.populations, n, config_.oversample);
    std::vector<float> costs(shape.chromosome_count());
    backend_.write_initial_population(*batch_, choose_initial_candidates(backend_, *batch_, config_.oversample), costs);
    if (host_cost_) cost_on_host(backend_.read_genes(*batch_), costs);
    totals_.evaluations += std::uint64_t(config_.oversample + 1) * shape.chromosome_count();
    states_.resize(shape.populations);
    for_each_population(backend_.threads(), shape.populations, [&](std::size_t p, ThreadPool* pool) {
        states_[p].costs.assign(costs.begin() + std::ptrdiff_t(p) * n, costs.begin() + std::ptrdiff_t(p + 1) * n);
        states_[p].order.resize(n);
        rank(states_[p], pool);
    });
    if (hook_) after_ranking();
    for (PopulationState& state : states_) record_best(state, config_, 0);
}

void Engine::resume(Checkpoint checkpoint) {
    backend_.write_genes(*batch_, checkpoint.genes);
    states_ = std::move(checkpoint.populations);
    for (PopulationState& state : states_) state.running = still_running(state.result, config_);
    totals_.evaluations = checkpoint.evaluations;
    totals_.bytes_to_backend = checkpoint.bytes_to_backend;
    totals_.bytes_from_backend = checkpoint.bytes_from_backend;
    totals_.migrants_moved = checkpoint.migrants_moved;
    totals_.migrants_sent = checkpoint.migrants_sent;
    totals_.migrants_received = checkpoint.migrants_received;
    generation_ = checkpoint.generation;
    if (hook_) {
        Populations populations = view();
        hook_->restore(populations, checkpoint);
    }
}

std::uint32_t Engine::running() const {
    return std::uint32_t(std::count_if(states_.begin(), states_.end(), [](const PopulationState& s) { return s.running; }));
}

bool Engine::done() const {
    return generation_ >= config_.max_generations || (running() == 0 && !config_.exchange);
}

std::vector<std::uint32_t> Engine::running_populations() const {
    std::vector<std::uint32_t> running;
    for (std::uint32_t p = 0; p < states_.size(); ++p) {
        if (states_[p].running) running.push_back(p);
    }
    return running;
}

void Engine::step() {
    refuse_after_failed_cost("step");
    ++generation_;
    const std::vector<std::uint32_t> running = running_populations();
    breed(running);
    const bool migrating = config_.islands.neighbours() > 0 && config_.islands.islands > 1;
    if (migrating && generation_ % config_.islands.period == 0) migrate();
    std::vector<bool> changed = hook_ ? after_ranking() : std::vector<bool>(states_.size(), false);
    for (std::uint32_t p : running) changed[p] = true;
    record_best_of(changed);
    if (checkpoint_due()) checkpoint(config_.checkpoint_path);
}

// The children of the running populations running[begin, end) this generation, into their places in children_:
// their dropped slots, each pair's two siblings from the pairing's draws.
void Engine::pair(const std::vector<std::uint32_t>& running, std::size_t begin, std::size_t end) {
    const std::uint32_t kept = config_.kept();
    const std::uint32_t per_population = config_.children();
    backend_.threads().parallel_for(end - begin, [&](std::uint64_t first, std::uint64_t last) {
        std::vector<float> kept_costs(kept);
        for (std::uint64_t r = begin + first; r < begin + last; ++r) {
            const std::uint32_t p = running[r];
            const PopulationState& state = states_[p];
            for (std::uint32_t i = 0; i < kept; ++i) kept_costs[i] = state.costs[state.order[i]];
            HostStream random(config_.seed, 0, stream_of(p), kernel::stream_tag(generation_, kernel::PURPOSE_PAIRING));
            const auto pairs = choose_pairs(setting_of(p).pairing, kept_costs, state.costs[state.order[kept]],
                                            (per_population + 1) / 2, config_.tournament_size, random);
            for (std::uint32_t j = 0; j < per_population; ++j) {
                children_[r * per_population + j] = {p, state.order[kept + j], state.order[pairs[j / 2].first],
                                                     state.order[pairs[j / 2].second], j};
            }
        }
    });
}

// Pairs, breeds and costs the children of every running population, then sorts each population again. Where
// the backend breeds apart from the host, in two halves of the populations: the host pairs the second half
// while the device breeds the first, and ranks the first while the device breeds the second. Populations are
// independent, so the halves change no result.
void Engine::breed(const std::vector<std::uint32_t>& running) {
    if (running.empty()) return;
    const std::size_t per_population = config_.children();
    children_.resize(running.size() * per_population);
    child_costs_.resize(children_.size());
    // A host cost reads the children back, which waits for both halves anyway.
    const std::size_t halves = backend_.breeds_apart_from_host() && running.size() >= 2 && !host_cost_ ? 2 : 1;
    const std::size_t bounds[3] = {0, halves == 2 ? running.size() / 2 : running.size(), running.size()};
    const auto half_of = [&](auto& values, std::size_t h) {
        return std::span(values).subspan(bounds[h] * per_population, (bounds[h + 1] - bounds[h]) * per_population);
    };
    std::uint32_t started = 0;
    try {
        for (; started < halves; ++started) {
            pair(running, bounds[started], bounds[started + 1]);
            backend_.start_breed(*batch_, started, generation_, half_of(children_, started),
                                 half_of(child_costs_, started));
        }
    } catch (...) {
        // Half 0 is in flight when pairing or starting half 1 fails: finished, so that the batch takes calls again
        // (a failure of that wait too leaves the first error to report).
        try {
            if (started == 1) backend_.finish_breed(*batch_, 0);
        } catch (...) {
        }
        throw;
    }
    for (std::size_t h = 0; h < halves; ++h) {
        try {
            backend_.finish_breed(*batch_, std::uint32_t(h));
        } catch (...) {
            // A failed wait on half 0 (a lost device) ends half 1 too, so that its error is the one reported, not
            // a later call's refusal of the half left in flight.
            try {
                if (h + 1 < halves) backend_.finish_breed(*batch_, std::uint32_t(h + 1));
            } catch (...) {
            }
            throw;
        }
        if (host_cost_) {
            std::vector<std::pair<std::uint32_t, std::uint32_t>> slots;
            for (const ChildRecord& child : children_) slots.push_back({child.population, child.chromosome});
            cost_on_host(backend_.read_chromosomes(*batch_, slots), child_costs_);
        }
        for_each_population(backend_.threads(), bounds[h + 1] - bounds[h], [&](std::size_t i, ThreadPool* sort_pool) {
            take_children(running, bounds[h] + i, sort_pool);
        });
    }
    totals_.evaluations += children_.size();
    totals_.bytes_to_backend += children_.size() * kChildRecordBytes;
    totals_.bytes_from_backend += children_.size() * 4;
}

// The host cost replaces the kernel's `costs` of the chromosomes `genes` [i][gene] holds. Until it has given
// costs without a NaN the engine's genes and costs disagree: failed_ says so, for good if it fails.
void Engine::cost_on_host(std::vector<float> genes, std::span<float> costs) {
    totals_.bytes_from_backend += genes.size() * sizeof(float);
    failed_ = true;
    host_cost_(std::move(genes), batch_->shape().genes, costs);
    for (std::size_t i = 0; i < costs.size(); ++i)
        if (std::isnan(costs[i]))
            throw InputError("ga: problem '" + problem_name_ + "' gave chromosome " + std::to_string(i) + " of " +
                             std::to_string(costs.size()) + " the cost NaN at generation " + std::to_string(generation_));
    failed_ = false;
}

void Engine::refuse_after_failed_cost(const char* call) const {
    if (failed_)
        throw InputError("ga: problem '" + problem_name_ + "' failed to cost generation " +
                         std::to_string(generation_) + ", so the engine refuses to " + call +
                         " again: a new engine resumed from a checkpoint written before it continues the run");
}

// The r-th running population takes its children's costs and is ranked again.
void Engine::take_children(const std::vector<std::uint32_t>& running, std::size_t r, ThreadPool* sort_pool) {
    const std::uint32_t per_population = config_.children();
    PopulationState& state = states_[running[r]];
    for (std::uint32_t j = 0; j < per_population; ++j) {
        state.costs[children_[r * per_population + j].chromosome] = child_costs_[r * per_population + j];
    }
    state.result.generations = generation_;
    rank_children(state, config_.kept(), sort_pool);
}

Engine::MigrationPlan Engine::plan_migration() const {
    MigrationPlan plan;
    const std::uint32_t problems = runs_ * clusters_;
    for (std::uint32_t q = 0; q < problems; ++q) {
        std::vector<IslandView> views;
        for (std::uint32_t i = 0; i < islands_; ++i) {
            const std::uint32_t p = q * islands_ + i;
            views.push_back({p, states_[p].order, stream_of(p)});
        }
        IslandStep step = plan_island_step(config_.islands, views, first_island_, config_.islands.islands,
                                           config_.seed, generation_);
        plan.moves.insert(plan.moves.end(), step.local.begin(), step.local.end());
        for (auto [sender, receiver] : step.outgoing) {
            MigrantPacket packet{q, sender, receiver, {}, {}};
            const std::uint32_t p = q * islands_ + (sender - first_island_);
            for (std::uint32_t j = 0; j < config_.islands.migrants; ++j) {
                plan.sources.push_back({p, states_[p].order[j]});
                packet.costs.push_back(states_[p].costs[states_[p].order[j]]);
            }
            plan.outgoing.push_back(std::move(packet));
        }
        for (IslandStep::Arrival& arrival : step.arrivals) plan.arrivals.push_back({q, std::move(arrival)});
    }
    return plan;
}

void Engine::migrate() {
    MigrationPlan plan = plan_migration();
    const std::uint32_t n = config_.population;
    // Costs follow their migrants on the host; both are read before anything moves.
    std::vector<std::pair<std::uint64_t, float>> new_costs;
    for (const Migration& m : plan.moves) {
        new_costs.push_back({std::uint64_t(m.to_population) * n + m.to_chromosome,
                             states_[m.from_population].costs[m.from_chromosome]});
    }
    const std::size_t packet_floats = std::size_t(config_.islands.migrants) * batch_->shape().genes;
    const std::vector<float> outgoing_genes = backend_.read_chromosomes(*batch_, plan.sources);
    for (std::size_t i = 0; i < plan.outgoing.size(); ++i) {
        const auto first = outgoing_genes.begin() + std::ptrdiff_t(i * packet_floats);
        plan.outgoing[i].genes.assign(first, first + std::ptrdiff_t(packet_floats));
    }
    backend_.migrate(*batch_, plan.moves);
    totals_.migrants_moved += plan.moves.size();
    totals_.migrants_sent += plan.sources.size();
    if (config_.exchange) receive_migrants(std::move(plan.arrivals), std::move(plan.outgoing), new_costs);
    for (auto [slot, cost] : new_costs) states_[slot / n].costs[slot % n] = cost;
    for_each_population(backend_.threads(), states_.size(), [&](std::size_t p, ThreadPool* pool) {
        rank(states_[p], pool);
        // A stopped island keeps its curve, but what it received may be better.
        if (!states_[p].running) states_[p].result.best_cost = states_[p].costs[states_[p].order[0]];
    });
}

// Sends this process's outgoing migrants, writes those that arrive over their slots and adds their costs to
// `new_costs`.
void Engine::receive_migrants(std::vector<std::pair<std::uint32_t, IslandStep::Arrival>> arrivals,
                              std::vector<MigrantPacket> outgoing, std::vector<std::pair<std::uint64_t, float>>& new_costs) {
    std::sort(arrivals.begin(), arrivals.end(), [](const auto& a, const auto& b) {
        return std::tie(a.first, a.second.to_island, a.second.from_island) <
               std::tie(b.first, b.second.to_island, b.second.from_island);
    });
    const std::vector<MigrantPacket> incoming =
        config_.exchange->exchange(generation_, islands_, std::move(outgoing), std::uint32_t(arrivals.size()));
    std::vector<std::pair<std::uint32_t, std::uint32_t>> landing;
    std::vector<float> genes, costs;
    for (std::size_t i = 0; i < arrivals.size(); ++i) {
        const auto& [q, arrival] = arrivals[i];
        const MigrantPacket& packet = incoming[i];
        if (packet.problem != q || packet.from_island != arrival.from_island || packet.to_island != arrival.to_island ||
            packet.costs.size() != arrival.chromosomes.size()) {
            throw InputError("ga: the migrants received do not match this rank's islands (a rank runs another configuration?)");
        }
        for (std::size_t j = 0; j < arrival.chromosomes.size(); ++j) {
            landing.push_back({arrival.population, arrival.chromosomes[j]});
            new_costs.push_back({std::uint64_t(arrival.population) * config_.population + arrival.chromosomes[j],
                                 packet.costs[j]});
        }
        genes.insert(genes.end(), packet.genes.begin(), packet.genes.end());
        costs.insert(costs.end(), packet.costs.begin(), packet.costs.end());
    }
    backend_.write_chromosomes(*batch_, landing, genes, costs);
    totals_.migrants_received += landing.size();
}

Populations Engine::view() {
    return {backend_, *batch_, states_, islands_, totals_};
}

// The problem's hook once the populations are ranked; returns the populations it re-costed.
std::vector<bool> Engine::after_ranking() {
    Populations populations = view();
    return hook_->after_ranking(populations);
}

// The populations marked in `changed` record their best cost of this generation and are judged against AC.
void Engine::record_best_of(const std::vector<bool>& changed) {
    for (std::uint32_t p = 0; p < states_.size(); ++p)
        if (changed[p]) record_best(states_[p], config_, generation_);
}


bool Engine::checkpoint_due() const {
    if (config_.checkpoint_path.empty()) return false;
    return generation_ % config_.checkpoint_every == 0 || running() == 0 || generation_ == config_.max_generations;
}

void Engine::checkpoint(const std::string& path) const {
    refuse_after_failed_cost("checkpoint");
    Checkpoint state{fingerprint_, generation_, batch_->shape(), states_, std::vector<std::vector<float>>(runs_),
                     totals_.evaluations, totals_.bytes_to_backend, totals_.bytes_from_backend,
                     totals_.migrants_moved, totals_.migrants_sent, totals_.migrants_received,
                     backend_.read_genes(*batch_), {}};
    if (hook_) hook_->save(*batch_, state);
    write_checkpoint(path, state);
}

std::uint32_t Engine::populations() const { return batch_->shape().populations; }

Engine::Chromosomes Engine::population(std::uint32_t p) const {
    if (p >= populations())
        throw InputError("ga: no population " + std::to_string(p) + ": the batch holds " + std::to_string(populations()));
    std::vector<std::pair<std::uint32_t, std::uint32_t>> slots;
    for (std::uint32_t c = 0; c < config_.population; ++c) slots.push_back({p, c});
    return {backend_.read_chromosomes(*batch_, slots), states_[p].costs};
}

// A run's trial: its problems' best islands, their costs averaged over its clusters.
TrialResult Engine::trial_result(std::uint32_t run, const std::vector<std::uint32_t>& representative) const {
    TrialResult trial;
    trial.setting = config_.settings[run / config_.trials];
    trial.trial = run % config_.trials;
    std::size_t curve_length = 0;
    for (std::uint32_t k = 0; k < clusters_; ++k) {
        const PopulationResult& population = states_[representative[run * clusters_ + k]].result;
        trial.steps = std::max(trial.steps, population.generations);
        curve_length = std::max(curve_length, population.best_cost_curve.size());
    }
    trial.cost_curve.assign(curve_length, 0.0f);
    for (std::uint32_t k = 0; k < clusters_; ++k) {
        const PopulationResult& population = states_[representative[run * clusters_ + k]].result;
        trial.cost += population.best_cost / float(clusters_);
        for (std::size_t g = 0; g < curve_length; ++g) {
            // A stopped population keeps its last best cost.
            trial.cost_curve[g] += population.best_cost_curve[std::min(g, population.best_cost_curve.size() - 1)] / float(clusters_);
        }
    }
    return trial;
}

Result Engine::result() const {
    Result result = totals_;
    const std::vector<float> best = best_chromosomes(backend_, *batch_, states_, islands_);
    const std::size_t run_genes = std::size_t(clusters_) * batch_->shape().genes;
    const std::vector<std::uint32_t> representative = best_islands(states_, islands_);
    for (std::uint32_t run = 0; run < runs_; ++run) {
        TrialResult trial = trial_result(run, representative);
        trial.best_genes.assign(best.begin() + std::ptrdiff_t(run * run_genes), best.begin() + std::ptrdiff_t((run + 1) * run_genes));
        result.trials.push_back(std::move(trial));
    }
    if (hook_) hook_->finish(best, result.trials);
    for (const PopulationState& state : states_) result.populations.push_back(state.result);
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
    return result;
}

}  // namespace pe::ga
