// What the module's parts share. module.cpp wraps the CLI (popengine.ga, popengine.learn); problems.cpp and
// engine.cpp the library itself (popengine.walk, popengine.problem, popengine.Backend, popengine.Engine). Both
// hand results back through results.cpp, so a run's dict has the same keys whichever way it ran.
#pragma once
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <algorithm>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "cli/flags.hpp"
#include "device_diagnostics.hpp"
#include "ga/ga.hpp"
#include "ga/problem.hpp"
#include "motion/reference.hpp"

namespace pe::python {

namespace py = pybind11;

template <typename T>
py::array_t<T> array(const std::vector<T>& values, std::vector<py::ssize_t> shape) {
    py::array_t<T> out(shape);
    std::copy(values.begin(), values.end(), out.mutable_data());
    return out;
}

// As the CLI exits 1 after a run the validation layer (POPENGINE_VALIDATION) reported on, the call fails.
class ValidationWatch {
public:
    void check() const {
        const std::uint64_t messages = pe::validation_message_count() - before_;
        if (messages != 0)
            throw std::runtime_error("popengine: the Vulkan validation layer reported " + std::to_string(messages) +
                                     " message(s) (POPENGINE_VALIDATION is set)");
    }

private:
    std::uint64_t before_ = pe::validation_message_count();
};

// A CLI command's keywords (dashes as underscores) as its argv, "popengine COMMAND --flag=value ...", checked
// against its flag table (module.cpp); parsed by the CLI's own Flags, so its checks and messages apply.
std::vector<std::string> command_line(const std::string& command, const py::kwargs& keywords,
                                      const std::vector<cli::Flag>& table);
void parse_command_line(cli::Flags& flags, std::vector<std::string> args);
// A keyword's str or path as text; TypeError naming `what` for anything else.
std::string path_text(const std::string& what, py::handle value);

// What an Engine optimises: the walk on a reference, or a built-in benchmark.
struct ProblemSpec {
    std::string name;                       // "walk" or the benchmark's
    std::optional<ga::Problem> benchmark;
    std::optional<motion::Reference> reference;   // the walk's
    std::string source;                     // the walk's: its file, the bundled walk's name, or "arrays"
};

// A run's per-trial arrays (setting-major): backend, evaluations, seconds, pairing, mating, trial, steps, cost,
// cost_curve [trials, generations + 1], best_chromosomes [trials, chromosomes, genes].
py::dict result_dict(const ga::Result& result, py::ssize_t chromosomes);
// The walk's: reference_source, channels, start [T], reference [F, T], motion_error, motion_error_curve and
// learned [trials, F, T].
void add_walk(py::dict& out, const std::string& source, const motion::Reference& reference, const ga::Result& result);
// A reference as the arrays popengine.walk(reference=...) takes: channels, start [T], values [F, T].
py::dict reference_arrays(const motion::Reference& reference);

// popengine.Engine's keywords as a ga::Config for `problem` (config_keywords.cpp).
ga::Config engine_config(const ProblemSpec& problem, const py::kwargs& keywords);

void bind_problems(py::module_& m);
void bind_engine(py::module_& m);

}  // namespace pe::python
