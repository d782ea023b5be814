// What one of learn's controllers did, as learn's table, Figure 8 files and summary.json report it: every run's
// error before and after the loop closure, the budget in error terms, the curves, and the GA at QL's budget.
#pragma once
#include <algorithm>
#include <cstdint>
#include <limits>
#include <numeric>
#include <optional>
#include <string>
#include <vector>

#include "../ga/ga.hpp"
#include "../motion/loop.hpp"
#include "../ql/ql.hpp"

namespace pe::cli {

double mean_abs_difference(const motion::Reference& a, const motion::Reference& b);

// What one controller's runs did, as the table, the Figure 8 files and summary.json report it. The budget is
// counted in error terms: one |learned - original| of one channel at one frame, what a GA cost and a QL reward
// are made of, so the two controllers' work compares however each spends it.
struct Outcome {
    std::string label;
    std::string unit;                    // what `iterations` counts: "generations" or "QL iterations"
    std::uint32_t iterations = 0;        // GA: generations of the slowest trial; QL: iterations
    std::vector<double> final_errors;    // per run: mean |written clip - written reference|, loops closed alike
    std::vector<double> open_errors;     // per run: mean |learned - reference| before the loop closure
    std::uint32_t best_run = 0;          // the lowest final error, first on ties
    double terms_per_run = 0;
    std::string budget;                  // how terms_per_run is counted
    double seconds = 0;
    // Per iteration from curve_first on (the GA: 0, the initial population; QL: 1, after its first iteration): the
    // lowest and the mean error over the runs, before the loop closure.
    std::uint32_t curve_first = 0;
    std::vector<double> curve_best, curve_mean;

    double best() const { return final_errors[best_run]; }
    double mean() const { return std::accumulate(final_errors.begin(), final_errors.end(), 0.0) / double(final_errors.size()); }
    double open_best() const { return *std::min_element(open_errors.begin(), open_errors.end()); }
    // The curve with NaN before curve_first, for a chart whose x is the iteration.
    std::vector<double> charted(const std::vector<double>& curve) const {
        std::vector<double> points(curve_first, std::numeric_limits<double>::quiet_NaN());
        points.insert(points.end(), curve.begin(), curve.end());
        return points;
    }
};

// The loop closure moves the reference too (its own seam is closed as the clips' are): a written clip is measured
// against the written reference, reference_cycle.bvh.
struct Closed {
    const motion::LoopTarget& loop;
    motion::Reference reference;   // close_loop(reference)
    double error(const motion::Reference& learned) const { return mean_abs_difference(motion::close_loop(learned, loop), reference); }
};

Outcome ga_outcome(const ga::Config& config, const ga::Result& result, const motion::Reference& reference,
                   const Closed& closed);

Outcome ql_outcome(const ql::Config& config, const ql::Result& result, const motion::Reference& reference,
                   const Closed& closed);

// The GA at QL's budget: its last generation whose error terms per run are within QL's, read off its curves.
// The generations after the initial population cost alike while every population runs (AC 0, learn's default).
struct EqualBudget {
    double budget = 0;                   // error terms per run: QL's
    double initial_terms = 0;            // the GA's initial population's, per run
    std::optional<std::uint32_t> generation;   // none where the initial population alone costs more
};

EqualBudget equal_budget(const ga::Config& config, const motion::Reference& reference, const Outcome& ga, const Outcome& ql);

void print_table(const Outcome& ga, const Outcome& ql, const EqualBudget& equal, std::uint32_t runs);

}  // namespace pe::cli
