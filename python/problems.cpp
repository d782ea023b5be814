// popengine.walk and popengine.problem: what an Engine optimises, as a popengine.Problem. The walk's reference
// comes from a BVH or CSV through the CLI's own loading (the same gait analysis and flags), or from NumPy arrays
// as they are.
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <span>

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

// The user's cost of an (n, G) float32 array, n costs back, as a ga::Problem::HostCost. The engine calls it
// without the GIL; the genes it hands over become the array's own memory, not copied. The callable is let go
// with the GIL, wherever its last copy dies.
ga::Problem::HostCost host_cost_of(py::object cost, const std::string& name) {
    const std::shared_ptr<py::object> callable(new py::object(std::move(cost)), [](py::object* object) {
        const py::gil_scoped_acquire gil;
        delete object;
    });
    return [callable, name](std::vector<float> genes, std::uint32_t g, std::span<float> costs) {
        const py::gil_scoped_acquire gil;
        auto owned = std::make_unique<std::vector<float>>(std::move(genes));
        const float* data = owned->data();
        const py::capsule base(owned.get(), [](void* v) { delete static_cast<std::vector<float>*>(v); });
        owned.release();
        const auto n = py::ssize_t(costs.size());
        const py::array_t<float> chromosomes({n, py::ssize_t(g)}, data, base);
        const py::object returned = (*callable)(chromosomes);
        const py::array any = py::array::ensure(returned);
        const char kind = any ? any.dtype().kind() : 'O';
        if (kind != 'f' && kind != 'i' && kind != 'u')
            throw py::value_error("popengine: problem '" + name + "': the cost returned " +
                                  (any ? "an array of dtype " + std::string(py::str(any.dtype())) : type_name(returned)) +
                                  "; expected " + std::to_string(n) + " numbers, one per chromosome");
        if (any.ndim() != 1 || any.shape(0) != n)
            throw py::value_error("popengine: problem '" + name + "': the cost returned shape " + shape_text(any) +
                                  " for " + std::to_string(n) + " chromosomes; expected (" + std::to_string(n) + ",)");
        const auto values = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(any);
        std::copy(values.data(), values.data() + n, costs.begin());
    };
}

std::shared_ptr<ProblemSpec> host_cost(const std::string& name, long long genes, const py::object& cost,
                                       const py::object& gene_range) {
    if (!PyCallable_Check(cost.ptr()))
        throw py::type_error("popengine.problem: cost takes a callable, not " + type_name(cost));
    if (gene_range.is_none())
        throw py::value_error("popengine.problem: problem '" + name + "' with a cost needs gene_range=m (genes in [-m, m))");
    const bool number = py::isinstance<py::float_>(gene_range) || py::isinstance<py::int_>(gene_range);
    if (!number || py::isinstance<py::bool_>(gene_range))
        throw py::type_error("popengine.problem: gene_range takes a number, not " + type_name(gene_range));
    auto spec = std::make_shared<ProblemSpec>();
    spec->name = name;
    try {
        spec->benchmark = ga::host_cost_problem(name, std::uint32_t(genes), gene_range.cast<float>(), host_cost_of(cost, name));
        spec->benchmark->validate();
    } catch (const InputError& error) {
        throw py::value_error(std::string("popengine.problem: ") + error.what());
    }
    return spec;
}

std::shared_ptr<ProblemSpec> benchmark(const std::string& name, const py::object& genes, const py::object& cost,
                                       const py::object& gene_range) {
    if (name == "walk") throw py::value_error("popengine.problem: the walk is popengine.walk()");
    if (!py::isinstance<py::int_>(genes) || py::isinstance<py::bool_>(genes))
        throw py::type_error("popengine.problem: genes takes an int, not " + type_name(genes));
    const auto count = genes.cast<long long>();
    if (count < 1 || count > 1000000)
        throw py::value_error("popengine.problem: genes must be in [1, 1e+06], got " + std::to_string(count));
    if (!cost.is_none()) return host_cost(name, count, cost, gene_range);
    if (!gene_range.is_none())
        throw py::value_error("popengine.problem: a benchmark has its own gene range; gene_range goes with cost=");
    auto spec = std::make_shared<ProblemSpec>();
    spec->name = name;
    try {
        spec->benchmark = ga::benchmark_problem(name, std::uint32_t(count));
    } catch (const InputError& error) {
        throw py::value_error(std::string("popengine.problem: ") + error.what());
    }
    return spec;
}

// A problem's property, None for the walk.
template <typename Get>
auto benchmark_only(const ProblemSpec& p, Get get) -> std::optional<decltype(get(*p.benchmark))> {
    if (!p.benchmark) return std::nullopt;
    return get(*p.benchmark);
}

std::string problem_repr(const ProblemSpec& p) {
    if (p.benchmark)
        return "popengine.problem('" + p.name + "', genes=" + std::to_string(p.benchmark->genes) +
               (p.benchmark->host_cost ? ", cost=..., gene_range=" + std::string(py::str(py::float_(p.benchmark->gene_range)))
                                       : std::string()) + ")";
    return "<popengine walk on " + p.source + ": " + std::to_string(p.reference->frames) + " frames x " +
           std::to_string(p.reference->transforms()) + " channels>";
}

}  // namespace

void bind_problems(py::module_& m) {
    py::class_<ProblemSpec, std::shared_ptr<ProblemSpec>>(m, "Problem",
        "What an Engine optimises: popengine.walk(...), popengine.problem(name, genes) or\n"
        "popengine.problem(name, genes, cost=..., gene_range=...).")
        .def_readonly("name", &ProblemSpec::name, "'walk', the benchmark's or the cost's name")
        .def_property_readonly("source",
            [](const ProblemSpec& p) { return p.reference ? std::optional(p.source) : std::nullopt; },
            "the walk's: its file, the bundled walk's name or 'arrays'; None for a benchmark")
        .def_property_readonly("reference", [](const ProblemSpec& p) {
            return p.reference ? py::object(reference_arrays(*p.reference)) : py::none(); },
            "the walk's reference as popengine.walk(reference=...) takes it: channels, start (T,), values (F, T)")
        .def_property_readonly("genes",
            [](const ProblemSpec& p) { return benchmark_only(p, [](const ga::Problem& b) { return b.genes; }); },
            "genes per chromosome, G; None for the walk")
        .def_property_readonly("gene_range",
            [](const ProblemSpec& p) { return benchmark_only(p, [](const ga::Problem& b) { return b.gene_range; }); },
            "m: genes are drawn and mutated in [-m, m); None for the walk")
        .def_property_readonly("optimum", [](const ProblemSpec& p) {
            return p.benchmark && !p.benchmark->host_cost ? std::optional(ga::benchmark(p.name).optimum) : std::nullopt; },
            "every coordinate of a benchmark's minimum; None for the walk and a problem with a cost")
        .def("__repr__", &problem_repr);
    m.def("walk", &walk, py::arg("reference") = py::none(),
        "walk(reference=None, **flags) -> Problem: the walk, learned from a reference motion.\n\n"
        "reference: a mapping {'channels': T names, 'start': (T,) numbers, 'values': (F, T) numbers}, taken as it\n"
        "is (Problem.reference and popengine.ga's channels/start/reference give one). Without it, the reference\n"
        "flags of `popengine ga` as keywords, loaded as the CLI loads them (the bundled walk by default):\n"
        "bvh, reference_csv, channels, cycle_start, cycle_end, frames, up.");
    m.def("problem", &benchmark, py::arg("name"), py::arg("genes") = 30, py::kw_only(), py::arg("cost") = py::none(),
          py::arg("gene_range") = py::none(),
          "problem(name, genes=30, *, cost=None, gene_range=None) -> Problem: a built-in benchmark, sphere,\n"
          "rastrigin, rosenbrock or ackley, of `genes` genes on its usual domain; or, with cost, a problem of your own\n"
          "called `name` (what checkpoints know it by) with genes in [-gene_range, gene_range).\n\n"
          "cost(genes) -> costs: genes is an (n, G) float32 array, the chromosomes bred since the last call (n = every\n"
          "population's at generation 0, since then their children), the array's own; costs n numbers, lower is\n"
          "better. The backend still breeds (one download of the children's genes a generation); an Engine on such a\n"
          "problem needs oversample=1 (its default there). A wrong shape or dtype, or a NaN cost, raises\n"
          "ValueError naming the problem; an exception from cost leaves step()/run(), and the Engine then refuses\n"
          "further steps and checkpoints.");
}

}  // namespace pe::python
