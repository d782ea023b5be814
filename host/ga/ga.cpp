#include "ga/ga.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <tuple>

#include "errors.hpp"
#include "ga/checkpoint.hpp"
#include "thread_pool.hpp"

namespace pe::ga {
namespace {

std::uint32_t mating_code(Mating mating) {
    switch (mating) {
        case Mating::two_point: return kernel::MATING_TWO_POINT;
        case Mating::uniform: return kernel::MATING_UNIFORM;
        case Mating::blend: return kernel::MATING_BLEND;
    }
    return kernel::MATING_BLEND;
}

// Sorts best first; ties broken by slot so that both backends, and every run, order alike.
void rank(PopulationState& state) {
    std::iota(state.order.begin(), state.order.end(), 0u);
    std::sort(state.order.begin(), state.order.end(), [&](std::uint32_t a, std::uint32_t b) {
        return state.costs[a] < state.costs[b] || (state.costs[a] == state.costs[b] && a < b);
    });
}

void record_best(PopulationState& state, const Config& config) {
    const float best = state.costs[state.order[0]];
    state.result.best_cost = best;
    state.result.best_cost_curve.push_back(best);
    state.running = still_running(state.result, config);
}

// Each problem's (setting, trial, cluster) best island: the population that stands for it in the results.
std::vector<std::uint32_t> best_islands(const std::vector<PopulationState>& states, std::uint32_t islands) {
    std::vector<std::uint32_t> best;
    for (std::uint32_t first = 0; first < states.size(); first += islands) {
        std::uint32_t chosen = first;
        for (std::uint32_t p = first + 1; p < first + islands; ++p) {
            if (states[p].result.best_cost < states[chosen].result.best_cost) chosen = p;
        }
        best.push_back(chosen);
    }
    return best;
}

// The learnt motion of every trial from its problems' best chromosomes, and its mean absolute error: the
// increments summed from the start pose, cluster after cluster.
void learnt_motions(Backend& backend, const Batch& batch, const std::vector<PopulationState>& states,
                    const motion::Reference& reference, std::uint32_t clusters, std::uint32_t islands,
                    std::vector<motion::Reference>& motions, std::vector<float>& errors) {
    std::vector<std::pair<std::uint32_t, std::uint32_t>> best;
    for (std::uint32_t p : best_islands(states, islands)) best.push_back({p, states[p].order[0]});
    const std::vector<float> genes = backend.read_chromosomes(batch, best);
    const std::uint32_t t_count = reference.transforms();
    const std::uint32_t g_count = batch.shape().genes;
    const auto runs = std::uint32_t(best.size() / clusters);
    motions.assign(runs, reference);
    errors.assign(runs, 0.0f);
    for (std::uint32_t run = 0; run < runs; ++run) {
        std::vector<float> pose = reference.start;
        for (std::uint32_t k = 0; k < clusters; ++k) {
            const float* chromosome = genes.data() + std::size_t(run * clusters + k) * g_count;
            for (std::uint32_t g = 0; g < g_count; ++g) {
                const std::uint32_t t = g % t_count;
                pose[t] += chromosome[g];
                motions[run].values[std::size_t(k + g / t_count) * t_count + t] = pose[t];
            }
        }
        double error = 0;
        for (std::size_t i = 0; i < reference.values.size(); ++i) error += std::abs(motions[run].values[i] - reference.values[i]);
        errors[run] = float(error / double(reference.values.size()));
    }
}

// The initial population: the best N of oversample x N candidates, which are generated, costed and dropped.
std::vector<PopulationState> initial_population(Backend& backend, Batch& batch, const Config& config, Result& result) {
    const BatchShape& shape = batch.shape();
    const std::uint32_t n = shape.chromosomes;
    std::vector<float> round_costs(shape.chromosome_count());
    std::vector<std::vector<std::pair<float, std::uint32_t>>> candidates(shape.populations);
    for (std::uint32_t round = 0; round < config.oversample; ++round) {
        backend.score_initial_candidates(batch, round, round_costs);
        for (std::uint32_t p = 0; p < shape.populations; ++p)
            for (std::uint32_t c = 0; c < n; ++c) candidates[p].push_back({round_costs[std::size_t(p) * n + c], round * n + c});
    }
    std::vector<std::uint32_t> chosen(shape.chromosome_count());
    backend.threads().parallel_for(shape.populations, [&](std::uint64_t begin, std::uint64_t end) {
        for (std::uint64_t p = begin; p < end; ++p) {
            std::partial_sort(candidates[p].begin(), candidates[p].begin() + n, candidates[p].end());
            for (std::uint32_t c = 0; c < n; ++c) chosen[p * n + c] = candidates[p][c].second;
        }
    });
    candidates.clear();
    std::vector<float> costs(shape.chromosome_count());
    backend.write_initial_population(batch, chosen, costs);
    result.evaluations += std::uint64_t(config.oversample + 1) * shape.chromosome_count();

    std::vector<PopulationState> states(shape.populations);
    for (std::uint32_t p = 0; p < shape.populations; ++p) {
        states[p].costs.assign(costs.begin() + std::ptrdiff_t(p) * n, costs.begin() + std::ptrdiff_t(p + 1) * n);
        states[p].order.resize(n);
        rank(states[p]);
        record_best(states[p], config);
    }
    return states;
}

// Refuses a checkpoint this run cannot continue, before anything is allocated.
void check_resumable(const Checkpoint& checkpoint, const Config& config, std::uint64_t expected_fingerprint,
                     const BatchShape& shape, std::uint32_t runs) {
    if (checkpoint.fingerprint != expected_fingerprint) {
        throw InputError("ga: the checkpoint " + config.resume_from +
                         " comes from another configuration or reference motion: only --mi may differ from the run "
                         "that wrote it");
    }
    if (checkpoint.shape.populations != shape.populations || checkpoint.shape.chromosomes != shape.chromosomes ||
        checkpoint.shape.genes != shape.genes || checkpoint.motion_error_curves.size() != runs) {
        throw InputError("ga: the checkpoint " + config.resume_from + " holds a batch of " +
                         checkpoint.shape.to_string() + ", this run needs " + shape.to_string());
    }
    if (checkpoint.generation > config.max_generations) {
        throw InputError("ga: the checkpoint " + config.resume_from + " is at generation " +
                         std::to_string(checkpoint.generation) + ", beyond the maximum generations MI " +
                         std::to_string(config.max_generations));
    }
}

}  // namespace

Mating parse_mating(const std::string& name) {
    if (name == "crossover") return Mating::two_point;
    if (name == "uniform") return Mating::uniform;
    if (name == "blend") return Mating::blend;
    throw InputError("unknown mating '" + name + "' (expected crossover, uniform or blend)");
}

std::string to_string(Mating mating) {
    switch (mating) {
        case Mating::two_point: return "crossover";
        case Mating::uniform: return "uniform";
        case Mating::blend: return "blend";
    }
    return "?";
}

Layout parse_layout(const std::string& name) {
    if (name == "clustered") return Layout::clustered;
    if (name == "whole") return Layout::whole_motion;
    throw InputError("unknown layout '" + name + "' (expected clustered or whole)");
}

std::string to_string(Layout layout) { return layout == Layout::clustered ? "clustered" : "whole"; }

std::uint32_t Config::kept() const { return std::uint32_t(std::lround(keep_fraction * population)); }

void Config::validate() const {
    if (population < 4) throw InputError("ga: the population size must be at least 4, got " + std::to_string(population));
    if (!(keep_fraction > 0.0 && keep_fraction < 1.0)) {
        throw InputError("ga: the keep fraction must be in (0, 1), got " + std::to_string(keep_fraction));
    }
    if (kept() < 2) throw InputError("ga: keeping " + std::to_string(kept()) + " chromosomes leaves fewer than 2 parents");
    if (kept() >= population) throw InputError("ga: the keep fraction leaves no room for children");
    if (oversample < 1) throw InputError("ga: the oversampling factor must be at least 1");
    if (settings.empty()) throw InputError("ga: no pairing x mating setting to run");
    if (trials < 1) throw InputError("ga: at least 1 trial is needed");
    if (!(blend_rate <= 1.0f)) throw InputError("ga: the blend rate must be in [0, 1] (or per gene)");
    if (!(mutation_rate >= 0.0 && mutation_rate <= 1.0)) {
        throw InputError("ga: the mutation rate must be in [0, 1], got " + std::to_string(mutation_rate));
    }
    if (tournament_size < 1 || tournament_size > kept()) {
        throw InputError("ga: the tournament size must be in [1, " + std::to_string(kept()) + "], got " +
                         std::to_string(tournament_size));
    }
    if (!(acceptable_cost >= 0.0)) throw InputError("ga: the acceptable cost AC must be >= 0");
    if (max_generations < 1) throw InputError("ga: the maximum generations MI must be at least 1");
    islands.validate(population);
    if (exchange && islands.islands % exchange->ranks() != 0) {
        throw InputError("ga: " + std::to_string(islands.islands) + " islands do not divide over " +
                         std::to_string(exchange->ranks()) + " ranks");
    }
    if (!checkpoint_path.empty()) {
        if (checkpoint_every < 1) throw InputError("ga: checkpoints must be written at least every 1 generation");
        const std::filesystem::path folder = std::filesystem::absolute(checkpoint_path).parent_path();
        if (!std::filesystem::is_directory(folder)) {
            throw InputError("ga: the checkpoint's folder " + folder.string() + " does not exist");
        }
    }
}

Targets targets_for(const motion::Reference& reference, Layout layout, CostKind cost, std::uint32_t runs,
                    std::uint32_t islands) {
    const std::uint32_t t_count = reference.transforms();
    Targets targets;
    targets.transforms = t_count;
    targets.cost = cost;
    if (layout == Layout::whole_motion) {
        targets.genes = reference.frames * t_count;
        targets.rows = reference.start;
        targets.rows.insert(targets.rows.end(), reference.values.begin(), reference.values.end());
        targets.row_of_population.assign(std::size_t(runs) * islands, 0);
        return targets;
    }
    targets.genes = t_count;
    for (std::uint32_t f = 0; f < reference.frames; ++f) {
        for (std::uint32_t t = 0; t < t_count; ++t) targets.rows.push_back(f == 0 ? reference.start[t] : reference.value(f - 1, t));
        for (std::uint32_t t = 0; t < t_count; ++t) targets.rows.push_back(reference.value(f, t));
    }
    for (std::uint32_t run = 0; run < runs; ++run)
        for (std::uint32_t f = 0; f < reference.frames; ++f)
            for (std::uint32_t island = 0; island < islands; ++island) targets.row_of_population.push_back(f);
    return targets;
}

std::vector<SettingSummary> summarize(const Result& result, const Config& config) {
    std::vector<SettingSummary> summaries;
    for (std::size_t s = 0; s < config.settings.size(); ++s) {
        SettingSummary summary;
        summary.setting = config.settings[s];
        std::size_t curve_length = 0;
        for (std::uint32_t t = 0; t < config.trials; ++t) {
            curve_length = std::max(curve_length, result.trials[s * config.trials + t].cost_curve.size());
        }
        summary.cost_curve.assign(curve_length, 0.0);
        for (std::uint32_t t = 0; t < config.trials; ++t) {
            const TrialResult& trial = result.trials[s * config.trials + t];
            summary.steps += double(trial.steps) / config.trials;
            summary.cost += double(trial.cost) / config.trials;
            summary.motion_error += double(trial.motion_error) / config.trials;
            for (std::size_t g = 0; g < curve_length; ++g) {
                summary.cost_curve[g] += trial.cost_curve[std::min(g, trial.cost_curve.size() - 1)] / config.trials;
            }
        }
        summaries.push_back(std::move(summary));
    }
    return summaries;
}

Result run(Backend& backend, const motion::Reference& reference, const Config& config, const Progress& progress) {
    const auto started = std::chrono::steady_clock::now();
    config.validate();
    if (reference.frames == 0 || reference.transforms() == 0) throw InputError("ga: the reference has no frames");
    const float gene_range = reference.largest_increment();
    if (!(gene_range > 0.0f)) throw InputError("ga: the reference does not move (its largest increment is 0)");

    const auto runs = std::uint32_t(config.settings.size() * config.trials);
    const std::uint32_t clusters = config.layout == Layout::clustered ? reference.frames : 1;
    const std::uint32_t n = config.population;
    const std::uint32_t islands = config.local_islands();
    // Population p is island p % islands of problem p / islands; problem q is cluster q % clusters of run q / clusters.
    const std::uint32_t problems = runs * clusters;
    Targets targets = targets_for(reference, config.layout, config.cost, runs, islands);
    const BatchShape shape{problems * islands, n, targets.genes};
    auto setting_of = [&](std::uint32_t p) -> const Setting& { return config.settings[p / islands / clusters / config.trials]; };
    // The population's index among every process's islands: what its random numbers are keyed by.
    const std::uint32_t first_island = config.exchange ? config.exchange->rank() * islands : 0;
    auto stream_of = [&](std::uint32_t p) { return p / islands * config.islands.islands + first_island + p % islands; };
    const std::uint64_t run_fingerprint = fingerprint(config, reference);
    Checkpoint resumed;
    if (!config.resume_from.empty()) {
        resumed = read_checkpoint(config.resume_from);
        check_resumable(resumed, config, run_fingerprint, shape, runs);
    }
    auto batch = backend.create_batch(shape, std::move(targets));

    GaParameters parameters;
    parameters.seed = config.seed;
    parameters.mutation_skips = mutation_skip_table(config.mutation_rate, shape.genes);
    for (std::uint32_t p = 0; p < shape.populations; ++p) {
        const Setting& setting = setting_of(p);
        parameters.populations.push_back({mating_code(setting.mating), config.blend_rate, gene_range, 0, stream_of(p)});
    }
    backend.set_ga_parameters(*batch, parameters);
    ThreadPool& threads = backend.threads();
    Result result;
    result.backend = backend.name();

    std::vector<PopulationState> states;
    std::vector<std::vector<float>> motion_error_curves(runs);
    std::uint32_t first_generation = 1;
    if (config.resume_from.empty()) {
        states = initial_population(backend, *batch, config, result);
    } else {
        backend.write_genes(*batch, resumed.genes);
        states = std::move(resumed.populations);
        for (PopulationState& state : states) state.running = still_running(state.result, config);
        motion_error_curves = std::move(resumed.motion_error_curves);
        result.evaluations = resumed.evaluations;
        result.bytes_to_backend = resumed.bytes_to_backend;
        result.bytes_from_backend = resumed.bytes_from_backend;
        first_generation = resumed.generation + 1;
        resumed = Checkpoint{};
    }
    auto running_count = [&] {
        return std::uint32_t(std::count_if(states.begin(), states.end(), [](const auto& s) { return s.running; }));
    };
    std::vector<motion::Reference> motions;
    std::vector<float> motion_errors;
    auto follow_motion = [&] {
        if (!config.follow_motion_error) return;
        learnt_motions(backend, *batch, states, reference, clusters, islands, motions, motion_errors);
        for (std::uint32_t r = 0; r < runs; ++r) motion_error_curves[r].push_back(motion_errors[r]);
    };
    auto save_checkpoint = [&](std::uint32_t generation) {
        Checkpoint checkpoint{run_fingerprint, generation, shape, states, motion_error_curves, result.evaluations,
                              result.bytes_to_backend, result.bytes_from_backend, backend.read_genes(*batch)};
        write_checkpoint(config.checkpoint_path, checkpoint);
    };
    if (first_generation == 1) {
        follow_motion();
        if (progress) progress(0, running_count());
    }

    // Every island takes part in every migration step, stopped or not, so that all processes agree on the links.
    auto migrate_islands = [&](std::uint32_t generation) {
        std::vector<Migration> moves;
        std::vector<MigrantPacket> outgoing;
        std::vector<std::pair<std::uint32_t, IslandStep::Arrival>> arrivals;   // (problem, arrival)
        std::vector<std::pair<std::uint32_t, std::uint32_t>> sources;          // the outgoing migrants
        for (std::uint32_t q = 0; q < problems; ++q) {
            std::vector<IslandView> views;
            for (std::uint32_t i = 0; i < islands; ++i) {
                views.push_back({q * islands + i, states[q * islands + i].order, stream_of(q * islands + i)});
            }
            IslandStep step = plan_island_step(config.islands, views, first_island, config.islands.islands, config.seed, generation);
            moves.insert(moves.end(), step.local.begin(), step.local.end());
            for (auto [sender, receiver] : step.outgoing) {
                MigrantPacket packet{q, sender, receiver, {}, {}};
                const std::uint32_t p = q * islands + (sender - first_island);
                for (std::uint32_t j = 0; j < config.islands.migrants; ++j) {
                    sources.push_back({p, states[p].order[j]});
                    packet.costs.push_back(states[p].costs[states[p].order[j]]);
                }
                outgoing.push_back(std::move(packet));
            }
            for (IslandStep::Arrival& arrival : step.arrivals) arrivals.push_back({q, std::move(arrival)});
        }
        // Costs follow their migrants on the host; both are read before anything moves.
        std::vector<std::pair<std::uint64_t, float>> new_costs;
        for (const Migration& m : moves) {
            new_costs.push_back({std::uint64_t(m.to_population) * n + m.to_chromosome,
                                 states[m.from_population].costs[m.from_chromosome]});
        }
        const std::vector<float> outgoing_genes = backend.read_chromosomes(*batch, sources);
        for (std::size_t i = 0; i < outgoing.size(); ++i) {
            const auto first = outgoing_genes.begin() + std::ptrdiff_t(i * config.islands.migrants * shape.genes);
            outgoing[i].genes.assign(first, first + std::ptrdiff_t(config.islands.migrants * shape.genes));
        }
        backend.migrate(*batch, moves);
        result.migrants_moved += moves.size();
        result.migrants_sent += sources.size();
        if (config.exchange) {
            std::sort(arrivals.begin(), arrivals.end(), [](const auto& a, const auto& b) {
                return std::tie(a.first, a.second.to_island, a.second.from_island) <
                       std::tie(b.first, b.second.to_island, b.second.from_island);
            });
            const std::vector<MigrantPacket> incoming =
                config.exchange->exchange(generation, islands, std::move(outgoing), std::uint32_t(arrivals.size()));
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
                    new_costs.push_back({std::uint64_t(arrival.population) * n + arrival.chromosomes[j], packet.costs[j]});
                }
                genes.insert(genes.end(), packet.genes.begin(), packet.genes.end());
                costs.insert(costs.end(), packet.costs.begin(), packet.costs.end());
            }
            backend.write_chromosomes(*batch, landing, genes, costs);
            result.migrants_received += landing.size();
        }
        for (auto [slot, cost] : new_costs) states[slot / n].costs[slot % n] = cost;
        threads.parallel_for(shape.populations, [&](std::uint64_t begin, std::uint64_t end) {
            for (std::uint64_t p = begin; p < end; ++p) {
                rank(states[p]);
                // A stopped island keeps its curve, but what it received may be better.
                if (!states[p].running) states[p].result.best_cost = states[p].costs[states[p].order[0]];
            }
        });
    };
    const bool migrating = config.islands.neighbours() > 0 && config.islands.islands > 1;

    const std::uint32_t kept = config.kept();
    const std::uint32_t children_per_population = config.children();
    std::vector<ChildRecord> children;
    std::vector<float> child_costs;
    std::vector<std::uint32_t> running;
    for (std::uint32_t generation = first_generation; generation <= config.max_generations; ++generation) {
        running.clear();
        for (std::uint32_t p = 0; p < shape.populations; ++p) {
            if (states[p].running) running.push_back(p);
        }
        // Other processes wait for this one's migrants until the last generation.
        if (running.empty() && !config.exchange) break;
        children.resize(running.size() * children_per_population);
        child_costs.resize(children.size());
        threads.parallel_for(running.size(), [&](std::uint64_t begin, std::uint64_t end) {
            for (std::uint64_t r = begin; r < end; ++r) {
                const std::uint32_t p = running[r];
                const PopulationState& state = states[p];
                std::vector<float> kept_costs(kept);
                for (std::uint32_t i = 0; i < kept; ++i) kept_costs[i] = state.costs[state.order[i]];
                HostStream random(config.seed, 0, stream_of(p), kernel::stream_tag(generation, kernel::PURPOSE_PAIRING));
                const Setting& setting = setting_of(p);
                const auto pairs = choose_pairs(setting.pairing, kept_costs, state.costs[state.order[kept]],
                                                (children_per_population + 1) / 2, config.tournament_size, random);
                for (std::uint32_t j = 0; j < children_per_population; ++j) {
                    children[r * children_per_population + j] = {p, state.order[kept + j], state.order[pairs[j / 2].first],
                                                                 state.order[pairs[j / 2].second], j};
                }
            }
        });
        if (!children.empty()) backend.breed(*batch, generation, children, child_costs);
        result.evaluations += children.size();
        result.bytes_to_backend += children.size() * 16;
        result.bytes_from_backend += children.size() * 4;
        threads.parallel_for(running.size(), [&](std::uint64_t begin, std::uint64_t end) {
            for (std::uint64_t r = begin; r < end; ++r) {
                PopulationState& state = states[running[r]];
                for (std::uint32_t j = 0; j < children_per_population; ++j) {
                    const ChildRecord& child = children[r * children_per_population + j];
                    state.costs[child.chromosome] = child_costs[r * children_per_population + j];
                }
                state.result.generations = generation;
                rank(state);
            }
        });
        if (migrating && generation % config.islands.period == 0) migrate_islands(generation);
        for (std::uint32_t p : running) record_best(states[p], config);
        follow_motion();
        const std::uint32_t still = running_count();
        if (progress) progress(generation, still);
        const bool last = still == 0 || generation == config.max_generations;
        if (!config.checkpoint_path.empty() && (generation % config.checkpoint_every == 0 || last)) {
            save_checkpoint(generation);
        }
    }

    // The learnt motions: without follow_motion_error, the run's one download of genes.
    learnt_motions(backend, *batch, states, reference, clusters, islands, motions, motion_errors);
    const std::vector<std::uint32_t> representative = best_islands(states, islands);
    for (std::uint32_t run_index = 0; run_index < runs; ++run_index) {
        TrialResult trial;
        trial.setting = config.settings[run_index / config.trials];
        trial.trial = run_index % config.trials;
        trial.learned = std::move(motions[run_index]);
        trial.motion_error = motion_errors[run_index];
        trial.motion_error_curve = std::move(motion_error_curves[run_index]);
        std::size_t curve_length = 0;
        for (std::uint32_t k = 0; k < clusters; ++k) {
            const PopulationResult& population = states[representative[run_index * clusters + k]].result;
            trial.steps = std::max(trial.steps, population.generations);
            curve_length = std::max(curve_length, population.best_cost_curve.size());
        }
        trial.cost_curve.assign(curve_length, 0.0f);
        for (std::uint32_t k = 0; k < clusters; ++k) {
            const PopulationResult& population = states[representative[run_index * clusters + k]].result;
            trial.cost += population.best_cost / float(clusters);
            for (std::size_t g = 0; g < curve_length; ++g) {
                // A stopped population keeps its last best cost.
                trial.cost_curve[g] += population.best_cost_curve[std::min(g, population.best_cost_curve.size() - 1)] / float(clusters);
            }
        }
        result.trials.push_back(std::move(trial));
    }
    for (PopulationState& state : states) result.populations.push_back(std::move(state.result));
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    return result;
}

}  // namespace pe::ga
