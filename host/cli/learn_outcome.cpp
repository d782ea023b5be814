#include "learn_outcome.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <sstream>

namespace pe::cli {

double mean_abs_difference(const motion::Reference& a, const motion::Reference& b) {
    double sum = 0;
    for (std::size_t i = 0; i < a.values.size(); ++i) sum += std::abs(a.values[i] - b.values[i]);
    return sum / double(a.values.size());
}

namespace {

std::uint32_t lowest(const std::vector<double>& values) {
    return std::uint32_t(std::min_element(values.begin(), values.end()) - values.begin());
}

void print_row(const std::string& label, const std::string& unit, std::uint32_t count, double best, double mean,
               double terms, const std::string& seconds) {
    std::cout << std::left << std::setw(34) << label << std::setw(15) << unit << std::right << std::setw(6) << count
              << std::setprecision(3) << std::setw(9) << best << std::setw(9) << mean << std::setprecision(0)
              << std::setw(17) << terms << std::setw(9) << seconds << "\n";
}

}  // namespace

Outcome ga_outcome(const ga::Config& config, const ga::Result& result, const motion::Reference& reference,
                   const Closed& closed) {
    Outcome outcome;
    outcome.unit = "generations";
    const ga::Setting setting = result.trials.front().setting;
    outcome.label = "GA " + ga::to_string(setting.pairing) + "/" + ga::to_string(setting.mating) + ", N=" +
                    std::to_string(config.population);
    for (const ga::TrialResult& trial : result.trials) {
        outcome.iterations = std::max(outcome.iterations, trial.steps);
        outcome.open_errors.push_back(trial.motion_error);
        outcome.final_errors.push_back(closed.error(trial.learned));
    }
    outcome.best_run = lowest(outcome.final_errors);
    const std::uint64_t genes = config.layout == ga::Layout::clustered ? reference.transforms()
                                                                       : std::uint64_t(reference.frames) * reference.transforms();
    outcome.terms_per_run = double(result.evaluations * genes) / double(result.trials.size());
    outcome.budget = "chromosomes costed (the initial candidates included) x " + std::to_string(genes) +
                     " genes each, per trial";
    outcome.seconds = result.seconds;
    // Every trial of one batch records its curve at every generation, so the curves have one length.
    for (std::size_t i = 0; i < result.trials.front().motion_error_curve.size(); ++i) {
        std::vector<double> at;
        for (const ga::TrialResult& trial : result.trials) at.push_back(trial.motion_error_curve[i]);
        outcome.curve_best.push_back(at[lowest(at)]);
        outcome.curve_mean.push_back(std::accumulate(at.begin(), at.end(), 0.0) / double(at.size()));
    }
    return outcome;
}

Outcome ql_outcome(const ql::Config& config, const ql::Result& result, const motion::Reference& reference,
                   const Closed& closed) {
    Outcome outcome;
    outcome.label = "QL " + std::to_string(config.steps) + " steps";
    outcome.unit = "QL iterations";
    outcome.iterations = result.iterations;
    for (std::uint32_t c = 0; c < result.characters; ++c) {
        outcome.open_errors.push_back(result.final_error(c));
        outcome.final_errors.push_back(closed.error(result.motion(reference, c)));
    }
    outcome.best_run = lowest(outcome.final_errors);
    outcome.terms_per_run = double(result.q_updates) / double(result.characters);
    outcome.budget = "Q-updates (one reward each) per character: iterations x steps x frames x channels";
    outcome.seconds = result.learn_seconds;
    outcome.curve_first = 1;
    outcome.curve_best = result.error_min;
    outcome.curve_mean = result.error_mean;
    return outcome;
}

EqualBudget equal_budget(const ga::Config& config, const motion::Reference& reference, const Outcome& ga, const Outcome& ql) {
    EqualBudget equal;
    equal.budget = ql.terms_per_run;
    const double clusters = config.layout == ga::Layout::clustered ? reference.frames : 1;
    const double genes = config.layout == ga::Layout::clustered ? reference.transforms() : double(reference.frames) * reference.transforms();
    equal.initial_terms = double(config.oversample + 1) * config.population * config.local_islands() * clusters * genes;
    if (equal.initial_terms > equal.budget || ga.iterations == 0) return equal;
    const double per_generation = (ga.terms_per_run - equal.initial_terms) / ga.iterations;
    const double generations = per_generation > 0 ? (equal.budget - equal.initial_terms) / per_generation : ga.iterations;
    equal.generation = std::uint32_t(std::min<double>(std::floor(generations), double(ga.curve_best.size() - 1)));
    return equal;
}

void print_table(const Outcome& ga, const Outcome& ql, const EqualBudget& equal, std::uint32_t runs) {
    std::cout << std::fixed << "\n"
              << std::left << std::setw(34) << ("controller, " + std::to_string(runs) + " runs each") << std::setw(15)
              << "unit" << std::right << std::setw(6) << "count" << std::setw(9) << "best" << std::setw(9) << "mean"
              << std::setw(17) << "error terms/run" << std::setw(9) << "seconds" << "\n";
    for (const Outcome* outcome : {&ga, &ql}) {
        std::ostringstream seconds;
        seconds << std::fixed << std::setprecision(2) << outcome->seconds;
        print_row(outcome->label, outcome->unit, outcome->iterations, outcome->best(), outcome->mean(),
                  outcome->terms_per_run, seconds.str());
    }
    if (equal.generation) {
        const std::uint32_t g = *equal.generation;
        const double terms = equal.initial_terms + (ga.terms_per_run - equal.initial_terms) * g / std::max(1u, ga.iterations);
        print_row("GA at QL's budget, before closure", "generations", g, ga.curve_best[g], ga.curve_mean[g], terms, "-");
    } else {
        std::cout << "GA at QL's budget: none (the GA's initial population alone costs " << std::setprecision(0)
                  << equal.initial_terms << " error terms per run)\n";
    }
    std::cout << std::setprecision(3) << "best, mean: the motion error, mean |learned - original|, of the best run and over the runs: "
              << "the clips as written against reference_cycle.bvh, loops closed alike (before the closure, against the "
              << "reference: GA best " << ga.open_best() << ", QL " << ql.open_best() << ")\n"
              << "equal iterations: the GA's " << ga.iterations << " generations against QL's " << ql.iterations
              << " iterations; equal budget: the GA's row at QL's error terms per run\n"
              << "error terms/run: the budget, |learned - original| terms computed per run (GA: " << ga.budget
              << "; QL: " << ql.budget << ")\n";
}

}  // namespace pe::cli
