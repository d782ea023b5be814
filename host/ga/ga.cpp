#include "ga.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "../errors.hpp"
#include "engine.hpp"
#include "../name_table.hpp"

namespace pe::ga {

namespace {

constexpr NameTable<Mating, 3> kMatings{{{Mating::two_point, "crossover"}, {Mating::uniform, "uniform"}, {Mating::blend, "blend"}}};
constexpr NameTable<Layout, 2> kLayouts{{{Layout::clustered, "clustered"}, {Layout::whole_motion, "whole"}}};
constexpr NameTable<Chaining, 2> kChainings{{{Chaining::learned, "learned"}, {Chaining::original, "original"}}};

}  // namespace

Mating parse_mating(const std::string& name) { return parse_name(kMatings, name, "mating"); }
std::string to_string(Mating mating) { return name_of(kMatings, mating); }
Layout parse_layout(const std::string& name) { return parse_name(kLayouts, name, "layout"); }
std::string to_string(Layout layout) { return name_of(kLayouts, layout); }
Chaining parse_chaining(const std::string& name) { return parse_name(kChainings, name, "chaining"); }
std::string to_string(Chaining chaining) { return name_of(kChainings, chaining); }

std::uint32_t Config::kept() const { return std::uint32_t(std::lround(keep_fraction * population)); }

void Config::validate() const {
    if (population < 4) throw InputError("ga: the population size must be at least 4, got " + std::to_string(population));
    if (!(keep_fraction > 0.0 && keep_fraction < 1.0)) {
        throw InputError("ga: the keep fraction must be in (0, 1), got " + std::to_string(keep_fraction));
    }
    if (kept() < 2) throw InputError("ga: keeping " + std::to_string(kept()) + " chromosomes leaves fewer than 2 parents");
    if (kept() >= population) throw InputError("ga: the keep fraction leaves no room for children");
    if (oversample < 1) throw InputError("ga: the oversampling factor must be at least 1");
    // Initial candidate round x N + c is a 32-bit index (Backend::score_initial_candidates).
    if (std::uint64_t(oversample) * population > (std::uint64_t(1) << 32)) {
        throw InputError("ga: oversample x N = " + std::to_string(oversample) + " x " + std::to_string(population) +
                         " initial candidates per population pass 2^32, the range of a candidate's 32-bit index");
    }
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
    // Generation g's random numbers are tagged g x 4 + purpose in 32 bits (kernels/ga.h stream_tag).
    if (max_generations >= (1u << 30)) {
        throw InputError("ga: the maximum generations MI must be below 2^30 (the random streams' 32-bit tags), got " +
                         std::to_string(max_generations));
    }
    islands.validate(population);
    if (exchange && islands.islands % exchange->ranks() != 0) {
        throw InputError("ga: " + std::to_string(islands.islands) + " islands do not divide over " +
                         std::to_string(exchange->ranks()) + " ranks");
    }
    // Each process would chain on its own best islands, and migrants would arrive costed from another base.
    if (exchange && exchange->ranks() > 1 && chaining == Chaining::learned && layout == Layout::clustered) {
        throw InputError("ga: learned chaining needs every island of a problem in one process; over MPI ranks use "
                         "the original chaining");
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
                    std::uint32_t islands, Chaining chaining) {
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
    const std::uint32_t row_sets = chaining == Chaining::learned ? runs : 1;
    for (std::uint32_t set = 0; set < row_sets; ++set) {
        for (std::uint32_t f = 0; f < reference.frames; ++f) {
            for (std::uint32_t t = 0; t < t_count; ++t) targets.rows.push_back(f == 0 ? reference.start[t] : reference.value(f - 1, t));
            for (std::uint32_t t = 0; t < t_count; ++t) targets.rows.push_back(reference.value(f, t));
        }
    }
    for (std::uint32_t run = 0; run < runs; ++run)
        for (std::uint32_t f = 0; f < reference.frames; ++f)
            for (std::uint32_t island = 0; island < islands; ++island)
                targets.row_of_population.push_back(chaining == Chaining::learned ? run * reference.frames + f : f);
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

namespace {

Result run_to_end(Engine& engine, const Progress& progress) {
    if (progress && engine.generation() == 0) progress(0, engine.running());
    while (!engine.done()) {
        engine.step();
        if (progress) progress(engine.generation(), engine.running());
    }
    return engine.result();
}

}  // namespace

Result run(Backend& backend, const motion::Reference& reference, const Config& config, const Progress& progress) {
    Engine engine(backend, reference, config);
    return run_to_end(engine, progress);
}

Result run(Backend& backend, const Problem& problem, const Config& config, const Progress& progress) {
    Engine engine(backend, problem, config);
    return run_to_end(engine, progress);
}

}  // namespace pe::ga
