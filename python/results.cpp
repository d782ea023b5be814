#include "binding.hpp"

#include <pybind11/stl.h>

namespace pe::python {
namespace {

// Per-trial curves of different lengths (a trial stops at AC) as rows of one array: a stopped trial holds its
// last value, as the CLI's setting averages count it.
template <typename Curve>
py::array_t<float> curves(const std::vector<ga::TrialResult>& trials, Curve curve) {
    std::size_t length = 0;
    for (const ga::TrialResult& trial : trials) length = std::max(length, curve(trial).size());
    std::vector<float> rows;
    for (const ga::TrialResult& trial : trials) {
        const std::vector<float>& values = curve(trial);
        rows.insert(rows.end(), values.begin(), values.end());
        rows.insert(rows.end(), length - values.size(), values.empty() ? 0.0f : values.back());
    }
    return array(rows, {py::ssize_t(trials.size()), py::ssize_t(length)});
}

}  // namespace

py::dict result_dict(const ga::Result& result, py::ssize_t chromosomes) {
    const auto trials = py::ssize_t(result.trials.size());
    std::vector<std::string> pairing, mating;
    std::vector<std::uint32_t> trial, steps;
    std::vector<float> cost, best;
    for (const ga::TrialResult& t : result.trials) {
        pairing.push_back(ga::to_string(t.setting.pairing));
        mating.push_back(ga::to_string(t.setting.mating));
        trial.push_back(t.trial);
        steps.push_back(t.steps);
        cost.push_back(t.cost);
        best.insert(best.end(), t.best_genes.begin(), t.best_genes.end());
    }
    const auto genes = py::ssize_t(trials ? result.trials.front().best_genes.size() : 0) / chromosomes;
    py::dict out;
    out["backend"] = result.backend;
    out["evaluations"] = result.evaluations;
    out["seconds"] = result.seconds;
    out["pairing"] = pairing;
    out["mating"] = mating;
    out["trial"] = array(trial, {trials});
    out["steps"] = array(steps, {trials});
    out["cost"] = array(cost, {trials});
    out["cost_curve"] = curves(result.trials, [](const ga::TrialResult& t) -> const auto& { return t.cost_curve; });
    out["best_chromosomes"] = array(best, {trials, chromosomes, genes});
    return out;
}

void add_walk(py::dict& out, const std::string& source, const motion::Reference& reference, const ga::Result& result) {
    const auto trials = py::ssize_t(result.trials.size());
    const auto frames = py::ssize_t(reference.frames), transforms = py::ssize_t(reference.transforms());
    std::vector<float> motion_error, learned;
    for (const ga::TrialResult& t : result.trials) {
        motion_error.push_back(t.motion_error);
        learned.insert(learned.end(), t.learned.values.begin(), t.learned.values.end());
    }
    out["reference_source"] = source;
    out["channels"] = reference.channels;
    out["start"] = array(reference.start, {transforms});
    out["reference"] = array(reference.values, {frames, transforms});
    out["motion_error"] = array(motion_error, {trials});
    out["motion_error_curve"] =
        curves(result.trials, [](const ga::TrialResult& t) -> const auto& { return t.motion_error_curve; });
    out["learned"] = array(learned, {trials, frames, transforms});
}

py::dict reference_arrays(const motion::Reference& reference) {
    py::dict out;
    out["channels"] = reference.channels;
    out["start"] = array(reference.start, {py::ssize_t(reference.transforms())});
    out["values"] = array(reference.values, {py::ssize_t(reference.frames), py::ssize_t(reference.transforms())});
    return out;
}

}  // namespace pe::python
