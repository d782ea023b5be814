// popengine.walk and popengine.problem: what an Engine optimises, as a popengine.Problem. The walk's reference
// comes from a BVH or CSV through the CLI's own loading (the same gait analysis and flags), or from NumPy arrays
// as they are.
#include <pybind11/stl.h>

#include <cmath>
#include <memory>

#include "binding.hpp"
#include "cli/common_flags.hpp"
#include "errors.hpp"

namespace pe::python {
namespace {

std::string type_name(py::handle value) { return py::str(py::type::of(value).attr("__name__")); }

// `value` as a C-ordered float32 array: TypeError unless it holds real numbers (bools and text are not).
py::array_t<float> numbers(py::handle value, const std::string& what) {
    const py::array any = py::array::ensure(value);
    const char kind = any ? any.dtype().kind() : 'O';
    if (kind != 'f' && kind != 'i' && kind != 'u')
        throw py::type_error("popengine.walk: reference " + what + " must be an array of numbers, not " +
                             (any ? "one of dtype " + std::string(py::str(any.dtype())) : type_name(value)));
    return py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(any);
}

std::string shape_text(const py::array& a) {
    std::string text = "(";
    for (py::ssize_t d = 0; d < a.ndim(); ++d) text += (d ? ", " : "") + std::to_string(a.shape(d));
    return text + (a.ndim() == 1 ? ",)" : ")");
}

std::vector<std::string> channel_names(py::handle value) {
    if (py::isinstance<py::str>(value) || !py::isinstance<py::sequence>(value))
        throw py::type_error("popengine.walk: reference channels must be a list of str, not " + type_name(value));
    std::vector<std::string> names;
    for (py::handle name : value) {
        if (!py::isinstance<py::str>(name))
            throw py::type_error("popengine.walk: reference channels must be a list of str, not of " + type_name(name));
        names.push_back(name.cast<std::string>());
    }
    if (names.empty()) throw py::value_error("popengine.walk: reference channels names no channel");
    return names;
}

std::vector<float> finite_values(const py::array_t<float>& a, const std::string& what) {
    std::vector<float> values(a.data(), a.data() + a.size());
    for (std::size_t i = 0; i < values.size(); ++i)
        if (!std::isfinite(values[i]))
            throw py::value_error("popengine.walk: reference " + what + " holds " + std::to_string(values[i]) +
                                  " at flat index " + std::to_string(i));
    return values;
}

// {"channels": T names, "start": (T,), "values": (F, T)}: the arrays popengine.ga returns and Problem.reference gives.
motion::Reference reference_of(const py::handle arrays) {
    if (!py::isinstance(arrays, py::module_::import("collections.abc").attr("Mapping")))
        throw py::type_error("popengine.walk: reference must be a mapping of channels, start and values, not " +
                             type_name(arrays));
    const py::object mapping = py::reinterpret_borrow<py::object>(arrays);
    for (const char* key : {"channels", "start", "values"})
        if (!mapping.contains(key))
            throw py::value_error(std::string("popengine.walk: reference has no '") + key +
                                  "' (it takes channels: T names, start: (T,), values: (F, T))");
    if (py::len(mapping) != 3) throw py::value_error("popengine.walk: reference takes only channels, start and values");
    motion::Reference reference;
    reference.channels = channel_names(mapping["channels"]);
    const auto t = py::ssize_t(reference.channels.size());
    const py::array_t<float> start = numbers(mapping["start"], "start"), values = numbers(mapping["values"], "values");
    if (start.ndim() != 1 || start.shape(0) != t)
        throw py::value_error("popengine.walk: reference start has shape " + shape_text(start) + "; expected (" +
                              std::to_string(t) + ",), a value per channel");
    if (values.ndim() != 2 || values.shape(1) != t || values.shape(0) < 1)
        throw py::value_error("popengine.walk: reference values has shape " + shape_text(values) + "; expected (F, " +
                              std::to_string(t) + "): F >= 1 frames of the " + std::to_string(t) + " channels");
    reference.start = finite_values(start, "start");
    reference.values = finite_values(values, "values");
    reference.frames = std::uint32_t(values.shape(0));
    return reference;
}

std::shared_ptr<ProblemSpec> walk(const py::object& reference, const py::kwargs& keywords) {
    auto spec = std::make_shared<ProblemSpec>();
    spec->name = "walk";
    if (!reference.is_none()) {
        if (!keywords.empty())
            throw py::value_error("popengine.walk: reference= is the motion itself; " +
                                  std::string(py::str(py::list(keywords.attr("keys")()))) + " do not apply to it");
        spec->reference = reference_of(reference);
        spec->source = "arrays";
        return spec;
    }
    cli::Flags flags("walk", "", cli::reference_flags());
    parse_command_line(flags, command_line("walk", keywords, cli::reference_flags()));
    cli::LoadedReference loaded;
    {
        py::gil_scoped_release release;
        loaded = cli::load_reference(flags);
    }
    spec->reference = std::move(loaded.reference);
    spec->source = loaded.source;
    return spec;
}

std::shared_ptr<ProblemSpec> benchmark(const std::string& name, const py::object& genes) {
    if (name == "walk") throw py::value_error("popengine.problem: the walk is popengine.walk()");
    if (!py::isinstance<py::int_>(genes) || py::isinstance<py::bool_>(genes))
        throw py::type_error("popengine.problem: genes takes an int, not " + type_name(genes));
    const auto count = genes.cast<long long>();
    if (count < 1 || count > 1000000)
        throw py::value_error("popengine.problem: genes must be in [1, 1e+06], got " + std::to_string(count));
    auto spec = std::make_shared<ProblemSpec>();
    spec->name = name;
    try {
        spec->benchmark = ga::benchmark_problem(name, std::uint32_t(count));
    } catch (const InputError& error) {
        throw py::value_error(std::string("popengine.problem: ") + error.what());
    }
    return spec;
}

// A benchmark's property, None for the walk.
template <typename Get>
auto benchmark_only(const ProblemSpec& p, Get get) -> std::optional<decltype(get(*p.benchmark))> {
    if (!p.benchmark) return std::nullopt;
    return get(*p.benchmark);
}

std::string problem_repr(const ProblemSpec& p) {
    if (p.benchmark) return "popengine.problem('" + p.name + "', genes=" + std::to_string(p.benchmark->genes) + ")";
    return "<popengine walk on " + p.source + ": " + std::to_string(p.reference->frames) + " frames x " +
           std::to_string(p.reference->transforms()) + " channels>";
}

}  // namespace

void bind_problems(py::module_& m) {
    py::class_<ProblemSpec, std::shared_ptr<ProblemSpec>>(m, "Problem",
        "What an Engine optimises: popengine.walk(...) or popengine.problem(name, genes).")
        .def_readonly("name", &ProblemSpec::name, "'walk' or the benchmark's name")
        .def_property_readonly("source",
            [](const ProblemSpec& p) { return p.reference ? std::optional(p.source) : std::nullopt; },
            "the walk's: its file, the bundled walk's name or 'arrays'; None for a benchmark")
        .def_property_readonly("reference", [](const ProblemSpec& p) {
            return p.reference ? py::object(reference_arrays(*p.reference)) : py::none(); },
            "the walk's reference as popengine.walk(reference=...) takes it: channels, start (T,), values (F, T)")
        .def_property_readonly("genes",
            [](const ProblemSpec& p) { return benchmark_only(p, [](const ga::Problem& b) { return b.genes; }); },
            "a benchmark's genes per chromosome, G")
        .def_property_readonly("gene_range",
            [](const ProblemSpec& p) { return benchmark_only(p, [](const ga::Problem& b) { return b.gene_range; }); },
            "a benchmark's m: genes are drawn in [-m, m)")
        .def_property_readonly("optimum", [](const ProblemSpec& p) {
            return benchmark_only(p, [&](const ga::Problem&) { return ga::benchmark(p.name).optimum; }); },
            "every coordinate of a benchmark's minimum")
        .def("__repr__", &problem_repr);
    m.def("walk", &walk, py::arg("reference") = py::none(),
        "walk(reference=None, **flags) -> Problem: the walk, learned from a reference motion.\n\n"
        "reference: a mapping {'channels': T names, 'start': (T,) numbers, 'values': (F, T) numbers}, taken as it\n"
        "is (Problem.reference and popengine.ga's channels/start/reference give one). Without it, the reference\n"
        "flags of `popengine ga` as keywords, loaded as the CLI loads them (the bundled walk by default):\n"
        "bvh, reference_csv, channels, cycle_start, cycle_end, frames, up.");
    m.def("problem", &benchmark, py::arg("name"), py::arg("genes") = 30,
          "problem(name, genes=30) -> Problem: a built-in benchmark, sphere, rastrigin, rosenbrock or ackley, of\n"
          "`genes` genes on its usual domain.");
}

}  // namespace pe::python
