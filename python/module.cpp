// The Python module `popengine`: the GA on the walk or a built-in benchmark with NumPy arrays out, and the main
// job. Keywords are the flags of `popengine ga` / `popengine learn` with dashes as underscores (mutation_rate=0.1
// is --mutation-rate 0.1), parsed by the CLI's own flag tables and checks, so a bad value is refused with the CLI's
// message as ValueError.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "cli/commands.hpp"
#include "cli/common_flags.hpp"
#include "cli/ga_output.hpp"
#include "errors.hpp"
#include "ga/ga.hpp"
#include "device_diagnostics.hpp"

namespace py = pybind11;

namespace {

// A keyword's value as the command line spells it. None means "the default", and is left out.
std::string flag_text(const std::string& keyword, py::handle value) {
    if (py::isinstance<py::str>(value)) return value.cast<std::string>();
    if (py::isinstance<py::bool_>(value)) throw py::type_error("popengine: " + keyword + " takes a number or text, not a bool");
    if (py::hasattr(value, "__index__")) return py::str(py::int_(py::reinterpret_borrow<py::object>(value)));
    // repr is the shortest text that reads back to the same double.
    if (py::hasattr(value, "__float__")) return py::repr(py::float_(py::reinterpret_borrow<py::object>(value)));
    if (py::hasattr(value, "__fspath__")) return py::module_::import("os").attr("fsdecode")(value).cast<std::string>();
    if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)) {   // pairing, mating, channels
        std::string joined;
        for (py::handle item : value) {
            if (!py::isinstance<py::str>(item)) throw py::type_error("popengine: " + keyword + " takes a list of str");
            joined += (joined.empty() ? "" : ",") + item.cast<std::string>();
        }
        return joined;
    }
    throw py::type_error("popengine: " + keyword + " takes a number, a str, a path or a list of str, not " +
                         std::string(py::str(py::type::of(value).attr("__name__"))));
}

// The command line ends a value at a NUL byte: "400\0garbage" would run with 400.
std::string flag_value(const std::string& keyword, py::handle value) {
    std::string text = flag_text(keyword, value);
    if (text.find('\0') != std::string::npos)
        throw pe::InputError("popengine: " + keyword + " holds a NUL character");
    return text;
}

// argv for the command: "popengine COMMAND --flag=value ...". The "=" form keeps a value from reading as a flag.
// A keyword the command does not take is named as such before its value's type is looked at.
std::vector<std::string> command_line(const std::string& command, const py::kwargs& keywords,
                                      const std::vector<pe::cli::Flag>& table) {
    std::vector<std::string> args = {"popengine", command};
    for (auto [key, value] : keywords) {
        if (value.is_none()) continue;
        std::string flag = key.cast<std::string>();
        for (char& c : flag) c = c == '_' ? '-' : c;
        const bool known = std::any_of(table.begin(), table.end(), [&](const pe::cli::Flag& f) { return f.name == flag; });
        if (!known)
            throw pe::InputError("popengine " + command + ": unknown flag --" + flag + " (keyword " + key.cast<std::string>() +
                                 "; help(popengine." + command + ") lists them)");
        args.push_back("--" + flag + "=" + flag_value(key.cast<std::string>(), value));
    }
    return args;
}

std::vector<char*> argv_of(std::vector<std::string>& args) {
    std::vector<char*> argv;
    for (std::string& arg : args) argv.push_back(arg.data());
    return argv;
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

template <typename T>
py::array_t<T> array(const std::vector<T>& values, std::vector<py::ssize_t> shape) {
    py::array_t<T> out(shape);
    std::copy(values.begin(), values.end(), out.mutable_data());
    return out;
}

// Per-trial curves of different lengths (a trial stops at AC) as rows of one array: a stopped trial holds its
// last value, as the CLI's setting averages count it.
template <typename Curve>
py::array_t<float> curves(const std::vector<pe::ga::TrialResult>& trials, Curve curve) {
    std::size_t length = 0;
    for (const pe::ga::TrialResult& trial : trials) length = std::max(length, curve(trial).size());
    std::vector<float> rows;
    for (const pe::ga::TrialResult& trial : trials) {
        const std::vector<float>& values = curve(trial);
        rows.insert(rows.end(), values.begin(), values.end());
        rows.insert(rows.end(), length - values.size(), values.empty() ? 0.0f : values.back());
    }
    return array(rows, {py::ssize_t(trials.size()), py::ssize_t(length)});
}

// popengine ga's keywords: the GA's, the problem's, the walk's reference and the backend's.
std::vector<pe::cli::Flag> ga_keywords() {
    using namespace pe::cli;
    return join_flags(ga_config_flags(), problem_flags(), reference_flags(), backend_flags());
}

// The walk's arrays: what it learned from, and what it learned.
void add_walk(py::dict& out, const pe::cli::LoadedReference& loaded, const pe::ga::Result& result) {
    const pe::motion::Reference& reference = loaded.reference;
    const auto trials = py::ssize_t(result.trials.size());
    const auto frames = py::ssize_t(reference.frames), transforms = py::ssize_t(reference.transforms());
    std::vector<float> motion_error, learned;
    for (const pe::ga::TrialResult& t : result.trials) {
        motion_error.push_back(t.motion_error);
        learned.insert(learned.end(), t.learned.values.begin(), t.learned.values.end());
    }
    out["reference_source"] = loaded.source;
    out["channels"] = reference.channels;
    out["start"] = array(reference.start, {transforms});
    out["reference"] = array(reference.values, {frames, transforms});
    out["motion_error"] = array(motion_error, {trials});
    out["motion_error_curve"] =
        curves(result.trials, [](const pe::ga::TrialResult& t) -> const auto& { return t.motion_error_curve; });
    out["learned"] = array(learned, {trials, frames, transforms});
}

py::dict ga(const py::kwargs& keywords) {
    using namespace pe;
    std::vector<std::string> args = command_line("ga", keywords, ga_keywords());
    std::vector<char*> argv = argv_of(args);
    cli::Flags flags("ga", "", ga_keywords());
    flags.parse(int(argv.size()), argv.data(), 2);
    ga::Config config = cli::ga_config_from(flags);
    const std::optional<ga::Problem> problem = cli::problem_from(flags);
    cli::use_problem_defaults(flags, problem, config);
    config.follow_motion_error = !problem;

    const ValidationWatch validation;
    std::optional<cli::LoadedReference> loaded;
    std::unique_ptr<Backend> backend;
    ga::Result result;
    {
        py::gil_scoped_release release;   // the run may take minutes: other Python threads go on
        if (!problem) loaded = cli::load_reference(flags);
        backend = cli::backend_from(flags);
        result = problem ? ga::run(*backend, *problem, config) : ga::run(*backend, loaded->reference, config);
    }
    validation.check();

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
    // A trial's best chromosomes: one per frame cluster in the walk's clustered layout, else one.
    const auto chromosomes = py::ssize_t(!problem && config.layout == ga::Layout::clustered ? loaded->reference.frames : 1);
    const auto genes = py::ssize_t(trials ? result.trials.front().best_genes.size() : 0) / chromosomes;
    py::dict out;
    out["problem"] = flags.text("problem");
    out["backend"] = result.backend;
    out["device"] = backend->device_description();
    out["evaluations"] = result.evaluations;
    out["seconds"] = result.seconds;
    out["pairing"] = pairing;
    out["mating"] = mating;
    out["trial"] = array(trial, {trials});
    out["steps"] = array(steps, {trials});
    out["cost"] = array(cost, {trials});
    out["cost_curve"] = curves(result.trials, [](const ga::TrialResult& t) -> const auto& { return t.cost_curve; });
    out["best_chromosomes"] = array(best, {trials, chromosomes, genes});
    if (problem) out["optimum"] = ga::benchmark(flags.text("problem")).optimum;
    else add_walk(out, *loaded, result);
    return out;
}

// The main job, `popengine learn`, with its own checks and safe outputs: the folder is written beside `out` and
// swapped in whole. Returns its summary.json.
py::object learn(const py::object& out, const py::kwargs& keywords) {
    std::vector<std::string> args = command_line("learn", keywords, pe::cli::learn_command_flags());
    const std::string folder = flag_value("out", out);
    args.push_back("--out=" + folder);
    std::vector<char*> argv = argv_of(args);
    const ValidationWatch validation;
    {
        py::gil_scoped_release release;
        pe::cli::run_learn(int(argv.size()), argv.data());
    }
    validation.check();
    py::object path = py::module_::import("pathlib").attr("Path")(folder) / py::str("summary.json");
    return py::module_::import("json").attr("loads")(path.attr("read_text")());
}

// The keywords a command takes, for help(): its flag table in keyword spelling, with defaults and ranges.
std::string keyword_help(const std::vector<pe::cli::Flag>& table) {
    std::ostringstream text;
    for (const pe::cli::Flag& flag : table) {
        std::string keyword = flag.name;
        for (char& c : keyword) c = c == '-' ? '_' : c;
        text << "  " << keyword << (flag.default_value.empty() ? "" : "=" + flag.default_value) << ": " << flag.help;
        if (flag.kind == pe::cli::Flag::Kind::integer || flag.kind == pe::cli::Flag::Kind::real)
            text << " " << pe::cli::range_text(flag);
        text << "\n";
    }
    return text.str();
}

}  // namespace

PYBIND11_MODULE(popengine, m) {
    m.doc() = "popengine: GA and Q-learning populations as Vulkan compute shaders, or on the CPU from the same kernels";
    // pe::InputError is a std::invalid_argument, which pybind11 raises as ValueError; std::bad_alloc is MemoryError.
    py::register_exception<pe::ResourceError>(m, "ResourceError", PyExc_MemoryError);
    // pybind11 keeps the pointer: the text lives as long as the process.
    static const std::string ga_doc =
        "ga(**flags) -> dict: runs `popengine ga`, every flag a keyword with dashes as underscores (a list for a\n"
        "comma list, None for the default); the CLI's checks refuse a bad value with ValueError.\n\n" +
        keyword_help(ga_keywords()) +
        "\nReturns problem, backend, device, evaluations, seconds and per trial (setting-major): pairing, mating,\n"
        "trial, steps, cost, cost_curve [trials, generations + 1] (a trial stopped at ac holds its last value),\n"
        "best_chromosomes [trials, chromosomes, genes] (the walk's clustered layout: one per frame, F x T; else\n"
        "one). A benchmark adds optimum (every coordinate of its minimum); the walk adds reference_source,\n"
        "channels, start [T], reference [F, T], motion_error, motion_error_curve and learned [trials, F, T].";
    m.def("ga", &ga, ga_doc.c_str());
    m.def("learn", &learn, py::arg("out") = "results",
          "learn(out='results', **flags) -> dict: the main job, `popengine learn --out OUT` (flags as for ga, and\n"
          "runs, ql_iterations, ql_steps); writes the results folder and returns its summary.json.");
    m.def("validation_messages", &pe::validation_message_count,
          "Vulkan validation messages seen by this process (POPENGINE_VALIDATION=1 turns the layer on).");
}
