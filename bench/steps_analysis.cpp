#include "steps_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "ga/ga.hpp"
#include "measure.hpp"

namespace pe::bench {
namespace {

struct Variant {
    std::string name;
    ga::Chaining chaining = ga::Chaining::learned;
    double acceptable_cost = 1.5;
    double mutation_rate = 0.05;
};

// One mating's trials of one variant, taken apart cluster by cluster.
struct MatingSteps {
    double steps = 0;            // the table's: the last generation its slowest cluster bred
    double first_below = 0;      // the generation by which every cluster had once been below AC
    double reopened = 0;         // clusters a moved base put back above AC after they had been below it
    double initial_best = 0;     // a cluster's best cost in the initial population
    double cost = 0;             // the trial's at its end (clustered: the mean of its clusters' best costs)
    std::map<std::uint32_t, int> slowest_frames;
    int trials = 0;
};

// The first generation whose best cost is below AC, or the last one recorded.
std::uint32_t first_below(const std::vector<float>& curve, double acceptable_cost) {
    for (std::uint32_t g = 0; g < curve.size(); ++g)
        if (curve[g] < acceptable_cost) return g;
    return std::uint32_t(curve.size() - 1);
}

bool reopened(const std::vector<float>& curve, double acceptable_cost) {
    const std::uint32_t first = first_below(curve, acceptable_cost);
    if (!(curve[first] < acceptable_cost)) return false;
    return std::any_of(curve.begin() + first, curve.end(), [&](float cost) { return cost >= acceptable_cost; });
}

ga::Config variant_config(const Variant& variant, std::uint32_t trials) {
    ga::Config config;
    config.population = 320;
    config.max_generations = 100;
    config.acceptable_cost = variant.acceptable_cost;
    config.mutation_rate = variant.mutation_rate;
    config.chaining = variant.chaining;
    config.trials = trials;
    config.settings.clear();
    for (ga::Pairing pairing : {ga::Pairing::top_bottom, ga::Pairing::random, ga::Pairing::rank_weighted,
                                ga::Pairing::cost_weighted, ga::Pairing::tournament})
        for (ga::Mating mating : {ga::Mating::two_point, ga::Mating::uniform, ga::Mating::blend})
            config.settings.push_back({pairing, mating});
    return config;
}

// Per mating, over every pairing and trial of one run.
std::map<ga::Mating, MatingSteps> take_apart(const ga::Result& result, const ga::Config& config, std::uint32_t clusters) {
    std::map<ga::Mating, MatingSteps> by_mating;
    for (std::size_t run = 0; run < result.trials.size(); ++run) {
        const ga::TrialResult& trial = result.trials[run];
        MatingSteps& steps = by_mating[trial.setting.mating];
        std::uint32_t first = 0, slowest = 0;
        for (std::uint32_t f = 0; f < clusters; ++f) {
            const ga::PopulationResult& cluster = result.populations[run * clusters + f];
            first = std::max(first, first_below(cluster.best_cost_curve, config.acceptable_cost));
            steps.reopened += reopened(cluster.best_cost_curve, config.acceptable_cost);
            steps.initial_best += cluster.best_cost_curve.front() / clusters;
            if (cluster.generations > result.populations[run * clusters + slowest].generations) slowest = f;
        }
        steps.steps += trial.steps;
        steps.cost += trial.cost;
        steps.first_below += first;
        ++steps.slowest_frames[slowest];
        ++steps.trials;
    }
    return by_mating;
}

std::string most_often_slowest(const MatingSteps& steps) {
    const auto mode = std::max_element(steps.slowest_frames.begin(), steps.slowest_frames.end(),
                                       [](const auto& a, const auto& b) { return a.second < b.second; });
    return std::to_string(mode->first) + " (" + fixed(100.0 * mode->second / steps.trials, 0) + "%)";
}

// Per channel and mating: mean |learnt - original| over every frame and trial, and the share of the clusters' best
// genes within 5% of the gene range's edge (|gene| >= 0.95 m_t), where only the initial draws and mutation put
// values (a blend lies between its parents).
void write_channel_errors(std::ostream& md, const ga::Result& result, const motion::Reference& reference) {
    const std::uint32_t transforms = reference.transforms();
    md << "\nWhere the learnt motion's error sits (the table's run): per channel, mean |learnt - original| over every"
       << " frame and trial, then (in brackets) the share of the clusters' best genes within 5% of the channel's gene"
       << " range [-m_t, m_t) edge.\n\n| mating |";
    for (const std::string& channel : reference.channels) md << " " << channel << " |";
    md << "\n|---|";
    for (std::uint32_t t = 0; t < transforms; ++t) md << "---|";
    for (ga::Mating mating : {ga::Mating::two_point, ga::Mating::uniform, ga::Mating::blend}) {
        std::vector<double> error(transforms, 0.0), at_edge(transforms, 0.0);
        int trials = 0;
        for (const ga::TrialResult& trial : result.trials) {
            if (trial.setting.mating != mating) continue;
            ++trials;
            for (std::uint32_t f = 0; f < reference.frames; ++f) {
                for (std::uint32_t t = 0; t < transforms; ++t) {
                    error[t] += std::abs(trial.learned.value(f, t) - reference.value(f, t)) / reference.frames;
                    const float gene = trial.best_genes[std::size_t(f) * transforms + t];
                    at_edge[t] += std::abs(gene) >= 0.95f * reference.largest_increment(t) ? 1.0 / reference.frames : 0.0;
                }
            }
        }
        md << "\n| " << ga::to_string(mating) << " |";
        for (std::uint32_t t = 0; t < transforms; ++t)
            md << " " << fixed(error[t] / trials, 2) << " (" << fixed(100.0 * at_edge[t] / trials, 0) << "%) |";
    }
    md << "\n| *m_t* |";
    for (std::uint32_t t = 0; t < transforms; ++t) md << " " << fixed(reference.largest_increment(t), 2) << " |";
    md << "\n";
}

}  // namespace

void write_steps_analysis(std::ostream& md, Backend& backend, const motion::Reference& reference, std::uint32_t trials) {
    const std::vector<Variant> variants = {
        {"the table (learned chaining, AC 1.5, mutation 0.05)"},
        {"original chaining", ga::Chaining::original},
        {"AC 1.0", ga::Chaining::learned, 1.0},
        {"AC 3.0", ga::Chaining::learned, 3.0},
        {"AC 0.1", ga::Chaining::learned, 0.1},
        {"AC 0.05", ga::Chaining::learned, 0.05},
        {"mutation 0.2", ga::Chaining::learned, 1.5, 0.2},
        {"AC 0 (all 100 generations)", ga::Chaining::learned, 0.0},
    };
    md << "\n## Table 2's steps taken apart (clustered, N = 320, MI = 100, " << trials << " trials a setting, backend "
       << backend.name() << ")\n\n"
       << "The table's run again with one factor changed at a time. Per mating, over the 5 pairings: *steps* as in the"
       << " table (the last generation a trial's slowest cluster bred); *first below AC*, the generation by which"
       << " every cluster of a trial had once been below AC; *reopened*, a trial's clusters that a moved base (learned"
       << " chaining) put back above AC after that; *initial best*, a cluster's best cost before the first"
       << " generation; the frame most often slowest; the trial's cost at its end.\n\n"
       << "| run | mating | steps | first below AC | reopened | initial best | slowest frame | cost |\n"
       << "|---|---|---|---|---|---|---|---|\n";
    ga::Result table_run;
    for (const Variant& variant : variants) {
        const ga::Config config = variant_config(variant, trials);
        ga::Result result = ga::run(backend, reference, config);
        const bool stops = variant.acceptable_cost > 0;   // AC 0: every trial runs to MI, nothing to take apart
        for (const auto& [mating, steps] : take_apart(result, config, reference.frames)) {
            const auto mean = [&](double sum) { return fixed(sum / steps.trials, 2); };
            md << "| " << variant.name << " | " << ga::to_string(mating) << " | " << mean(steps.steps) << " | "
               << (stops ? mean(steps.first_below) : "-") << " | " << (stops ? mean(steps.reopened) : "-") << " | "
               << mean(steps.initial_best) << " | " << (stops ? most_often_slowest(steps) : "-") << " | "
               << fixed(steps.cost / steps.trials, 3) << " |\n";
        }
        if (&variant == &variants.front()) table_run = std::move(result);
        std::cerr << "popengine_experiments: steps analysis, " << variant.name << " done\n";
    }
    write_channel_errors(md, table_run, reference);
}

}  // namespace pe::bench
