// The Python module `popengine`, and its CLI half: the GA on the walk or a built-in benchmark with NumPy arrays
// out, and the main job. Keywords are the flags of `popengine ga` / `popengine learn` with dashes as underscores
// (mutation_rate=0.1 is --mutation-rate 0.1), parsed by the CLI's own flag tables and checks, so a bad value is
// refused with the CLI's message as ValueError. The library's own API: problems.cpp and engine.cpp.
#include <pybind11/stl.h>

#include <algorithm>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "binding.hpp"
#include "cli/commands.hpp"
#include "cli/common_flags.hpp"
#include "cli/ga_output.hpp"
#include "errors.hpp"

namespace pe::python {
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
        throw InputError("popengine: " + keyword + " holds a NUL character");
    return text;
}

}  // namespace

// argv for the command: "popengine COMMAND --flag=value ...". The "=" form keeps a value from reading as a flag.
// A keyword the command does not take is named as such before its value's type is looked at.
std::vector<std::string> command_line(const std::string& command, const py::kwargs& keywords,
                                      const std::vector<cli::Flag>& table) {
    std::vector<std::string> args = {"popengine", command};
    for (auto [key, value] : keywords) {
        if (value.is_none()) continue;
        std::string flag = key.cast<std::string>();
        for (char& c : flag) c = c == '_' ? '-' : c;
        const bool known = std::any_of(table.begin(), table.end(), [&](const cli::Flag& f) { return f.name == flag; });
        if (!known)
            throw InputError("popengine " + command + ": unknown flag --" + flag + " (keyword " + key.cast<std::string>() +
                             "; help(popengine." + command + ") lists them)");
        args.push_back("--" + flag + "=" + flag_value(key.cast<std::string>(), value));
    }
    return args;
}

void parse_command_line(cli::Flags& flags, std::vector<std::string> args) {
    std::vector<char*> argv;
    for (std::string& arg : args) argv.push_back(arg.data());
    flags.parse(int(argv.size()), argv.data(), 2);
}

std::string path_text(const std::string& what, py::handle value) {
    if (py::isinstance<py::str>(value) || py::hasattr(value, "__fspath__"))
        return py::module_::import("os").attr("fsdecode")(value).cast<std::string>();
    throw py::type_error(what + " takes a str or a path, not " + std::string(py::str(py::type::of(value).attr("__name__"))));
}

namespace {

// popengine ga's keywords: the GA's, the problem's, the walk's reference and the backend's.
std::vector<cli::Flag> ga_keywords() {
    using namespace cli;
    return join_flags(ga_config_flags(), problem_flags(), reference_flags(), backend_flags());
}

py::dict ga(const py::kwargs& keywords) {
    cli::Flags flags("ga", "", ga_keywords());
    parse_command_line(flags, command_line("ga", keywords, ga_keywords()));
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

    // A trial's best chromosomes: one per frame cluster in the walk's clustered layout, else one.
    const auto chromosomes = py::ssize_t(!problem && config.layout == ga::Layout::clustered ? loaded->reference.frames : 1);
    py::dict out = result_dict(result, chromosomes);
    out["problem"] = flags.text("problem");
    out["device"] = backend->device_description();
    if (problem) out["optimum"] = ga::benchmark(flags.text("problem")).optimum;
    else add_walk(out, loaded->source, loaded->reference, result);
    return out;
}

// The main job, `popengine learn`, with its own checks and safe outputs: the folder is written beside `out` and
// swapped in whole. Returns its summary.json.
py::object learn(const py::object& out, const py::kwargs& keywords) {
    std::vector<std::string> args = command_line("learn", keywords, cli::learn_command_flags());
    const std::string folder = flag_value("out", out);
    args.push_back("--out=" + folder);
    std::vector<char*> argv;
    for (std::string& arg : args) argv.push_back(arg.data());
    const ValidationWatch validation;
    {
        py::gil_scoped_release release;
        cli::run_learn(int(argv.size()), argv.data());
    }
    validation.check();
    py::object path = py::module_::import("pathlib").attr("Path")(folder) / py::str("summary.json");
    return py::module_::import("json").attr("loads")(path.attr("read_text")());
}

// The keywords a command takes, for help(): its flag table in keyword spelling, with defaults and ranges.
std::string keyword_help(const std::vector<cli::Flag>& table) {
    std::ostringstream text;
    for (const cli::Flag& flag : table) {
        std::string keyword = flag.name;
        for (char& c : keyword) c = c == '-' ? '_' : c;
        text << "  " << keyword << (flag.default_value.empty() ? "" : "=" + flag.default_value) << ": " << flag.help;
        if (flag.kind == cli::Flag::Kind::integer || flag.kind == cli::Flag::Kind::real)
            text << " " << cli::range_text(flag);
        text << "\n";
    }
    return text.str();
}

}  // namespace
}  // namespace pe::python

PYBIND11_MODULE(popengine, m) {
    using namespace pe::python;
    m.doc() = "popengine: GA and Q-learning populations as Vulkan compute shaders, or on the CPU from the same kernels";
    // pe::InputError is a std::invalid_argument, which pybind11 raises as ValueError; std::bad_alloc is MemoryError.
    py::register_exception<pe::ResourceError>(m, "ResourceError", PyExc_MemoryError);
    py::register_exception<pe::DeviceError>(m, "DeviceError", PyExc_RuntimeError);
    bind_problems(m);
    bind_engine(m);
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
