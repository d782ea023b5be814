#include "ga/engine.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <numeric>
#include <tuple>

#include "errors.hpp"
#include "ga/rank_sort.hpp"
#include "ga/run_size.hpp"
#include "thread_pool.hpp"

namespace pe::ga {
namespace {

// The rank order as one integer per chromosome: the cost's bits made to ascend with it (negative costs
// flipped whole, the others above them; -0 counted as +0, a NaN last), and the slot in the low word breaks ties
// as rank() does.
std::uint64_t rank_key(float cost, std::uint32_t slot) {
    std::uint32_t bits;
    std::memcpy(&bits, &cost, sizeof(bits));
    if (bits == 0x80000000u) bits = 0;
    bits = std::isnan(cost) ? 0xFFFFFFFFu : (bits & 0x80000000u) ? ~bits : bits | 0x80000000u;
    return std::uint64_t(bits) << 32 | slot;
}

// Sorts in parts on every thread of `pool` (where given and worth it), then merges the parts.
void sort_keys(std::vector<std::uint64_t>& keys, ThreadPool* pool) {
    const std::size_t parts = pool ? pool->size() : 1;
    if (parts < 2 || keys.size() < 65536) {
        radix_sort(keys.data(), keys.data() + keys.size());
        return;
    }
    std::vector<std::size_t> bounds(parts + 1);
    for (std::size_t i = 0; i <= parts; ++i) bounds[i] = keys.size() * i / parts;
    pool->parallel_for(parts, [&](std::uint64_t begin, std::uint64_t end) {
        for (std::uint64_t i = begin; i < end; ++i) radix_sort(keys.data() + bounds[i], keys.data() + bounds[i + 1]);
    });
    for (std::size_t width = 1; width < parts; width *= 2) {
        for (std::size_t i = 0; i + width < parts; i += 2 * width) {
            std::inplace_merge(keys.begin() + bounds[i], keys.begin() + bounds[i + width],
                               keys.begin() + bounds[std::min(i + 2 * width, parts)]);
        }
    }
}

// Sorts best first; ties broken by slot so that both backends, and every run, order alike.
void rank(PopulationState& state, ThreadPool* pool) {
    std::vector<std::uint64_t> keys(state.order.size());
    for (std::uint32_t slot = 0; slot < keys.size(); ++slot) keys[slot] = rank_key(state.costs[slot], slot);
    sort_keys(keys, pool);
    std::transform(keys.begin(), keys.end(), state.order.begin(), [](std::uint64_t key) { return std::uint32_t(key); });
}

// Runs work(p, pool) for every population: populations spread over the threads, or, where they are fewer than
// the threads, one after another with the threads handed to each.
void for_each_population(ThreadPool& threads, std::size_t count, const std::function<void(std::size_t, ThreadPool*)>& work) {
    if (count < threads.size()) {
        for (std::size_t p = 0; p < count; ++p) work(p, &threads);
        return;
    }
    threads.parallel_for(count, [&](std::uint64_t begin, std::uint64_t end) {
        for (std::uint64_t p = begin; p < end; ++p) work(p, nullptr);
    });
}

// rank() after a generation, cheaper: only the dropped slots took new costs, so the survivors keep their order,
// the children are sorted among themselves and merged in, giving the same order as sorting all.
void rank_children(PopulationState& state, std::uint32_t kept, ThreadPool* pool) {
    const auto survivors_end = state.order.begin() + kept;
    std::vector<std::uint64_t> children(state.order.size() - kept);
    std::transform(survivors_end, state.order.end(), children.begin(),
                   [&](std::uint32_t slot) { return rank_key(state.costs[slot], slot); });
    sort_keys(children, pool);
    std::vector<std::uint32_t> survivors(state.order.begin(), survivors_end);
    auto child = children.begin();
    auto survivor = survivors.begin();
    for (std::uint32_t& slot : state.order) {
        const bool take_child = survivor == survivors.end() ||
                                (child != children.end() && *child < rank_key(state.costs[*survivor], *survivor));
        slot = take_child ? std::uint32_t(*child++) : *survivor++;
    }
}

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

// Each problem's (setting, trial, cluster) best island by its current costs: the population that stands for it
// in the results and in learned chaining.
std::vector<std::uint32_t> best_islands(const std::vector<PopulationState>& states, std::uint32_t islands) {
    // In rank order, so a NaN best never wins.
    const auto best_of = [&](std::uint32_t p) { return rank_key(states[p].costs[states[p].order[0]], 0) >> 32; };
    std::vector<std::uint32_t> best;
    for (std::uint32_t first = 0; first < states.size(); first += islands) {
        std::uint32_t chosen = first;
        for (std::uint32_t p = first + 1; p < first + islands; ++p) {
            if (best_of(p) < best_of(chosen)) chosen = p;
        }
        best.push_back(chosen);
    }
    return best;
}

// The best chromosome of every problem's best island, [problem][gene].
std::vector<float> best_chromosomes(Backend& backend, const Batch& batch, const std::vector<PopulationState>& states,
                                    std::uint32_t islands) {
    std::vector<std::pair<std::uint32_t, std::uint32_t>> best;
    for (std::uint32_t p : best_islands(states, islands)) best.push_back({p, states[p].order[0]});
    return backend.read_chromosomes(batch, best);
}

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

// The best N of oversample x N candidates of every population: chosen[p * N + c] names slot c's candidate.
std::vector<std::uint32_t> choose_initial_candidates(Backend& backend, Batch& batch, std::uint32_t oversample) {
    const BatchShape& shape = batch.shape();
    const std::uint32_t n = shape.chromosomes;
    std::vector<float> round_costs(shape.chromosome_count());
    std::vector<std::vector<std::uint64_t>> candidates(shape.populations);   // rank keys of (cost, candidate)
    for (std::uint32_t round = 0; round < oversample; ++round) {
        backend.score_initial_candidates(batch, round, round_costs);
        for (std::uint32_t p = 0; p < shape.populations; ++p)
            for (std::uint32_t c = 0; c < n; ++c) candidates[p].push_back(rank_key(round_costs[std::size_t(p) * n + c], round * n + c));
    }
    std::vector<std::uint32_t> chosen(shape.chromosome_count());
    for_each_population(backend.threads(), shape.populations, [&](std::size_t p, ThreadPool* pool) {
        std::vector<std::uint64_t>& keys = candidates[p];
        std::nth_element(keys.begin(), keys.begin() + n, keys.end());
        keys.resize(n);
        sort_keys(keys, pool);
        for (std::uint32_t c = 0; c < n; ++c) chosen[p * n + c] = std::uint32_t(keys[c]);
    });
    return chosen;
}

// A child record as the device receives it; its cost comes back as 4 bytes.
constexpr std::uint64_t kChildRecordBytes = 16;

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

}  // namespace

// What one migration step moves, planned on the host before anything moves.
struct Engine::MigrationPlan {
    std::vector<Migration> moves;                                          // within this process
    std::vector<MigrantPacket> outgoing;                                   // to other processes, genes still missing
    std::vector<std::pair<std::uint32_t, std::uint32_t>> sources;         // the outgoing migrants, packet by packet
    std::vector<std::pair<std::uint32_t, IslandStep::Arrival>> arrivals;  // (problem, arrival) from other processes
};

// What the engine runs on: the batch's targets and what follows from the problem.
struct Engine::Definition {
    std::optional<motion::Reference> reference;   // the walk's
    Targets targets;
    std::uint32_t clusters = 1;                   // populations of a run
    std::vector<float> gene_ranges;               // per transformation (Targets::transforms)
    std::uint64_t fingerprint = 0;
};

Engine::Definition Engine::walk(const Backend& backend, const motion::Reference& reference, const Config& config) {
    config.validate();
    check_walk_fits(backend, reference, config);
    Definition walk{reference, {}, config.layout == Layout::clustered ? reference.frames : 1, gene_ranges_of(reference),
                    fingerprint(config, reference)};
    walk.targets = targets_for(reference, config.layout, config.cost, std::uint32_t(config.settings.size() * config.trials),
                               config.local_islands(), config.chaining);
    return walk;
}

Engine::Definition Engine::definition_of(const Backend& backend, const Problem& problem, const Config& config) {
    config.validate();
    problem.validate();
    check_problem_fits(backend, problem, config);
    if (config.follow_motion_error) throw InputError("ga: following the motion error needs the walk, not a problem");
    Definition definition{std::nullopt, {}, 1, {problem.gene_range}, fingerprint(config, problem)};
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

Engine::Engine(Backend& backend, const motion::Reference& reference, const Config& config)
    : Engine(backend, config, walk(backend, reference, config)) {}

Engine::Engine(Backend& backend, const Problem& problem, const Config& config)
    : Engine(backend, config, definition_of(backend, problem, config)) {}

Engine::Engine(Backend& backend, const Config& config, Definition definition)
    : backend_(backend), reference_(std::move(definition.reference)), config_(config),
      started_(std::chrono::steady_clock::now()) {
    runs_ = std::uint32_t(config_.settings.size() * config_.trials);
    clusters_ = definition.clusters;
    islands_ = config_.local_islands();
    first_island_ = config_.exchange ? config_.exchange->rank() * islands_ : 0;
    fingerprint_ = definition.fingerprint;
    chains_learned_ = reference_ && config_.layout == Layout::clustered && config_.chaining == Chaining::learned;
    const BatchShape shape{runs_ * clusters_ * islands_, config_.population, definition.targets.genes};
    Checkpoint resumed;
    if (!config_.resume_from.empty()) {
        resumed = read_checkpoint(config_.resume_from);
        // Learned chaining stores one base (T = G values) per cluster of every run.
        check_resumable(resumed, config_, fingerprint_, shape, runs_, chains_learned_ ? std::size_t(runs_) * clusters_ * shape.genes : 0);
    }
    batch_ = backend_.create_batch(shape, std::move(definition.targets));
    set_parameters(definition.gene_ranges);
    totals_.backend = backend_.name();
    motion_error_curves_.resize(runs_);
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
    parameters.mutation_skips = mutation_skip_table(config_.mutation_rate, batch_->shape().genes);
    parameters.gene_ranges = gene_ranges;
    for (std::uint32_t p = 0; p < batch_->shape().populations; ++p) {
        parameters.populations.push_back({setting_of(p).mating, config_.blend_rate, 0, 0, stream_of(p)});
    }
    backend_.set_ga_parameters(*batch_, parameters);
}

void Engine::start() {
    const BatchShape& shape = batch_->shape();
    const std::uint32_t n = shape.chromosomes;
    check_candidates_fit(shape.populations, n, config_.oversample);
    std::vector<float> costs(shape.chromosome_count());
    backend_.write_initial_population(*batch_, choose_initial_candidates(backend_, *batch_, config_.oversample), costs);
    totals_.evaluations += std::uint64_t(config_.oversample + 1) * shape.chromosome_count();
    states_.resize(shape.populations);
    for_each_population(backend_.threads(), shape.populations, [&](std::size_t p, ThreadPool* pool) {
        states_[p].costs.assign(costs.begin() + std::ptrdiff_t(p) * n, costs.begin() + std::ptrdiff_t(p + 1) * n);
        states_[p].order.resize(n);
        rank(states_[p], pool);
    });
    std::vector<float> best;
    chain(best);
    for (PopulationState& state : states_) record_best(state, config_, 0);
    follow_motion(best);
}

void Engine::resume(Checkpoint checkpoint) {
    backend_.write_genes(*batch_, checkpoint.genes);
    states_ = std::move(checkpoint.populations);
    for (PopulationState& state : states_) state.running = still_running(state.result, config_);
    motion_error_curves_ = std::move(checkpoint.motion_error_curves);
    totals_.evaluations = checkpoint.evaluations;
    totals_.bytes_to_backend = checkpoint.bytes_to_backend;
    totals_.bytes_from_backend = checkpoint.bytes_from_backend;
    totals_.migrants_moved = checkpoint.migrants_moved;
    totals_.migrants_sent = checkpoint.migrants_sent;
    totals_.migrants_received = checkpoint.migrants_received;
    generation_ = checkpoint.generation;
    if (chains_learned_) restore_bases(checkpoint.bases);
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
    ++generation_;
    const std::vector<std::uint32_t> running = running_populations();
    breed(running);
    const bool migrating = config_.islands.neighbours() > 0 && config_.islands.islands > 1;
    if (migrating && generation_ % config_.islands.period == 0) migrate();
    std::vector<float> best;
    std::vector<bool> changed = chain(best);
    for (std::uint32_t p : running) changed[p] = true;
    record_best_of(changed);
    follow_motion(best);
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
    const std::size_t halves = backend_.breeds_apart_from_host() && running.size() >= 2 ? 2 : 1;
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
        for_each_population(backend_.threads(), bounds[h + 1] - bounds[h], [&](std::size_t i, ThreadPool* sort_pool) {
            take_children(running, bounds[h] + i, sort_pool);
        });
    }
    totals_.evaluations += children_.size();
    totals_.bytes_to_backend += children_.size() * kChildRecordBytes;
    totals_.bytes_from_backend += children_.size() * 4;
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

// The populations marked in `changed` record their best cost of this generation and are judged against AC.
void Engine::record_best_of(const std::vector<bool>& changed) {
    for (std::uint32_t p = 0; p < states_.size(); ++p)
        if (changed[p]) record_best(states_[p], config_, generation_);
}

// Learned chaining (engine.hpp's chain()): moves the bases to the chained best pose, re-costs the populations
// whose base moved on the backend and re-ranks them, until no base moves (at most clusters + 1 passes). Each
// pass moves best chromosomes (problems x G floats) and the re-costed populations' costs (N floats each) to the
// host and the moved rows (T + G floats and an index each) to the backend. Returns the populations that were
// re-costed, and in `best` the best chromosomes the bases were chained from (empty where it did not chain).
std::vector<bool> Engine::chain(std::vector<float>& best) {
    std::vector<bool> recosted(states_.size(), false);
    best.clear();
    if (!chains_learned_) return recosted;
    const std::uint32_t n = config_.population;
    const Targets& targets = batch_->targets();
    for (std::uint32_t pass = 0; pass <= clusters_; ++pass) {
        best = best_chromosomes(backend_, *batch_, states_, islands_);
        totals_.bytes_from_backend += std::uint64_t(runs_) * clusters_ * batch_->shape().genes * 4;
        const std::vector<std::uint32_t> moved = move_bases(best);
        if (moved.empty()) break;
        best.clear();   // the re-sort below may change them
        totals_.bytes_to_backend += moved.size() * (std::uint64_t(targets.row_stride()) + 1) * 4;
        std::vector<bool> row_moved(targets.row_count(), false);
        for (std::uint32_t row : moved) row_moved[row] = true;
        std::vector<std::uint32_t> affected;
        for (std::uint32_t p = 0; p < states_.size(); ++p)
            if (row_moved[targets.row_of_population[p]]) affected.push_back(p);
        std::vector<float> costs(affected.size() * std::size_t(n));
        backend_.evaluate_populations(*batch_, affected, costs);
        totals_.evaluations += costs.size();
        totals_.bytes_from_backend += costs.size() * 4;
        for_each_population(backend_.threads(), affected.size(), [&](std::size_t i, ThreadPool* pool) {
            PopulationState& state = states_[affected[i]];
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
std::vector<std::uint32_t> Engine::move_bases(const std::vector<float>& best) {
    const Targets& targets = batch_->targets();
    const std::uint32_t t_count = targets.transforms;
    const std::uint32_t stride = targets.row_stride();
    std::vector<std::uint32_t> moved;
    std::vector<float> poses;
    for (std::uint32_t run = 0; run < runs_; ++run) {
        std::vector<float> pose = reference_->start;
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
    if (!moved.empty()) set_bases(moved, poses);
    return moved;
}

// The named rows' bases set to `poses` ([i][transform]), on the host and the backend; their originals stay.
void Engine::set_bases(const std::vector<std::uint32_t>& rows, const std::vector<float>& poses) {
    const Targets& targets = batch_->targets();
    const std::uint32_t t_count = targets.transforms;
    std::vector<float> values;
    for (std::size_t i = 0; i < rows.size(); ++i) {
        const float* current = targets.rows.data() + std::size_t(rows[i]) * targets.row_stride();
        values.insert(values.end(), poses.begin() + std::ptrdiff_t(i * t_count), poses.begin() + std::ptrdiff_t((i + 1) * t_count));
        values.insert(values.end(), current + t_count, current + targets.row_stride());
    }
    backend_.set_target_rows(*batch_, rows, values);
}

// Learned chaining: every cluster's base, [row][transform], as the backend's targets hold it.
std::vector<float> Engine::bases() const {
    const Targets& targets = batch_->targets();
    std::vector<float> bases;
    for (std::uint64_t row = 0; row < targets.row_count(); ++row) {
        const auto first = targets.rows.begin() + std::ptrdiff_t(row * targets.row_stride());
        bases.insert(bases.end(), first, first + targets.transforms);
    }
    return bases;
}

// Puts a checkpoint's bases back, every row's originals kept.
void Engine::restore_bases(const std::vector<float>& bases) {
    std::vector<std::uint32_t> rows(batch_->targets().row_count());
    std::iota(rows.begin(), rows.end(), 0u);
    set_bases(rows, bases);
}

// `best`: the current best chromosomes where chain() already downloaded them, else empty.
void Engine::follow_motion(const std::vector<float>& best) {
    if (!config_.follow_motion_error) return;
    const LearntMotions learnt = learnt_motions(
        *reference_, best.empty() ? best_chromosomes(backend_, *batch_, states_, islands_) : best, clusters_,
        batch_->shape().genes);
    for (std::uint32_t r = 0; r < runs_; ++r) motion_error_curves_[r].push_back(learnt.errors[r]);
}

bool Engine::checkpoint_due() const {
    if (config_.checkpoint_path.empty()) return false;
    return generation_ % config_.checkpoint_every == 0 || running() == 0 || generation_ == config_.max_generations;
}

void Engine::checkpoint(const std::string& path) const {
    const Checkpoint state{fingerprint_, generation_, batch_->shape(), states_, motion_error_curves_,
                           totals_.evaluations, totals_.bytes_to_backend, totals_.bytes_from_backend,
                           totals_.migrants_moved, totals_.migrants_sent, totals_.migrants_received,
                           backend_.read_genes(*batch_), chains_learned_ ? bases() : std::vector<float>{}};
    write_checkpoint(path, state);
}

// A run's trial: its problems' best islands, their costs averaged over its clusters.
TrialResult Engine::trial_result(std::uint32_t run, const std::vector<std::uint32_t>& representative) const {
    TrialResult trial;
    trial.setting = config_.settings[run / config_.trials];
    trial.trial = run % config_.trials;
    trial.motion_error_curve = motion_error_curves_[run];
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
    LearntMotions learnt;
    if (reference_) learnt = learnt_motions(*reference_, best, clusters_, batch_->shape().genes);
    const std::vector<std::uint32_t> representative = best_islands(states_, islands_);
    for (std::uint32_t run = 0; run < runs_; ++run) {
        TrialResult trial = trial_result(run, representative);
        trial.best_genes.assign(best.begin() + std::ptrdiff_t(run * run_genes), best.begin() + std::ptrdiff_t((run + 1) * run_genes));
        if (reference_) {
            trial.learned = std::move(learnt.motions[run]);
            trial.motion_error = learnt.errors[run];
        }
        result.trials.push_back(std::move(trial));
    }
    for (const PopulationState& state : states_) result.populations.push_back(state.result);
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
    return result;
}

}  // namespace pe::ga
