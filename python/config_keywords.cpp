// popengine.Engine's keywords: the fields of ga::Config (ga/ga.hpp) under their Python names, each checked for
// its type here and for its value by the library (Config::validate, the enums' name tables), whose messages
// say what is wrong.
#include <pybind11/stl.h>

#include <climits>

#include "binding.hpp"
#include "errors.hpp"
#include "ga/islands.hpp"

namespace pe::python {
namespace {

[[noreturn]] void wrong_type(const std::string& key, const char* expected, py::handle value) {
    throw py::type_error("popengine.Engine: " + key + " takes " + expected + ", not " +
                         std::string(py::str(py::type::of(value).attr("__name__"))));
}

std::uint64_t whole(const std::string& key, py::handle value, std::uint64_t max) {
    if (py::isinstance<py::bool_>(value) || !py::hasattr(value, "__index__")) wrong_type(key, "an int", value);
    const py::int_ number = py::reinterpret_borrow<py::object>(value);
    if (number < py::int_(0) || number > py::int_(max))
        throw py::value_error("popengine.Engine: " + key + " must be in [0, " + std::to_string(max) + "], got " +
                              std::string(py::repr(number)));
    return number.cast<std::uint64_t>();
}

std::uint32_t count(const std::string& key, py::handle value) { return std::uint32_t(whole(key, value, UINT32_MAX)); }

double real(const std::string& key, py::handle value) {
    if (py::isinstance<py::bool_>(value) || py::isinstance<py::str>(value) || !py::hasattr(value, "__float__"))
        wrong_type(key, "a number", value);
    return py::float_(py::reinterpret_borrow<py::object>(value)).cast<double>();
}

// A name the library parses, its message prefixed with the keyword.
template <typename Parse>
auto parsed(const std::string& key, py::handle value, Parse parse) {
    if (!py::isinstance<py::str>(value)) wrong_type(key, "a str", value);
    try {
        return parse(value.cast<std::string>());
    } catch (const InputError& error) {
        throw py::value_error("popengine.Engine: " + key + ": " + error.what());
    }
}

// A name or a list of names: pairing=["random", "tournament"].
template <typename Parse>
auto parsed_list(const std::string& key, py::handle value, Parse parse) {
    std::vector<decltype(parse(std::string()))> values;
    if (py::isinstance<py::str>(value)) return decltype(values){parsed(key, value, parse)};
    if (!py::isinstance<py::list>(value) && !py::isinstance<py::tuple>(value)) wrong_type(key, "a str or a list of str", value);
    for (py::handle item : value) values.push_back(parsed(key, item, parse));
    if (values.empty()) throw py::value_error("popengine.Engine: " + key + " lists no value");
    return values;
}

bool flag(const std::string& key, py::handle value) {
    if (!py::isinstance<py::bool_>(value)) wrong_type(key, "a bool", value);
    return value.cast<bool>();
}

float blend(const std::string& key, py::handle value) {
    const double b = real(key, value);
    if (!(b >= 0.0 && b <= 1.0))
        throw py::value_error("popengine.Engine: blend_rate must be in [0, 1], or None (drawn per gene)");
    return float(b);
}

// The settings are every pairing with every mating, as the CLI's lists make them.
struct Draft {
    ga::Config config;
    std::vector<ga::Pairing> pairings = {config.settings.front().pairing};
    std::vector<ga::Mating> matings = {config.settings.front().mating};
};
using Key = std::string;
using Value = py::handle;
using Setter = void (*)(Draft&, const Key&, Value);

const std::vector<std::pair<std::string, Setter>>& setters() {
    static const std::vector<std::pair<std::string, Setter>> table = {
        {"population", [](Draft& d, const Key& k, Value v) { d.config.population = count(k, v); }},
        {"keep", [](Draft& d, const Key& k, Value v) { d.config.keep_fraction = real(k, v); }},
        {"oversample", [](Draft& d, const Key& k, Value v) { d.config.oversample = count(k, v); }},
        {"pairing", [](Draft& d, const Key& k, Value v) { d.pairings = parsed_list(k, v, ga::parse_pairing); }},
        {"mating", [](Draft& d, const Key& k, Value v) { d.matings = parsed_list(k, v, ga::parse_mating); }},
        {"blend_rate", [](Draft& d, const Key& k, Value v) { d.config.blend_rate = blend(k, v); }},
        {"mutation_rate", [](Draft& d, const Key& k, Value v) { d.config.mutation_rate = real(k, v); }},
        {"tournament_size", [](Draft& d, const Key& k, Value v) { d.config.tournament_size = count(k, v); }},
        {"acceptable_cost", [](Draft& d, const Key& k, Value v) { d.config.acceptable_cost = real(k, v); }},
        {"max_generations", [](Draft& d, const Key& k, Value v) { d.config.max_generations = count(k, v); }},
        {"trials", [](Draft& d, const Key& k, Value v) { d.config.trials = count(k, v); }},
        {"seed", [](Draft& d, const Key& k, Value v) { d.config.seed = whole(k, v, UINT64_MAX); }},
        {"layout", [](Draft& d, const Key& k, Value v) { d.config.layout = parsed(k, v, ga::parse_layout); }},
        {"chaining", [](Draft& d, const Key& k, Value v) { d.config.chaining = parsed(k, v, ga::parse_chaining); }},
        {"cost", [](Draft& d, const Key& k, Value v) { d.config.cost = parsed(k, v, parse_cost_kind); }},
        {"follow_motion_error", [](Draft& d, const Key& k, Value v) {
             d.config.follow_motion_error = flag(k, v); }},
        {"islands", [](Draft& d, const Key& k, Value v) { d.config.islands.islands = count(k, v); }},
        {"topology", [](Draft& d, const Key& k, Value v) {
             d.config.islands.topology = parsed(k, v, ga::parse_topology); }},
        {"replacement", [](Draft& d, const Key& k, Value v) {
             d.config.islands.replacement = parsed(k, v, ga::parse_replacement); }},
        {"migration_period", [](Draft& d, const Key& k, Value v) { d.config.islands.period = count(k, v); }},
        {"migrants", [](Draft& d, const Key& k, Value v) { d.config.islands.migrants = count(k, v); }},
        {"checkpoint", [](Draft& d, const Key& k, Value v) {
             d.config.checkpoint_path = path_text("popengine.Engine: " + k, v); }},
        {"checkpoint_every", [](Draft& d, const Key& k, Value v) { d.config.checkpoint_every = count(k, v); }},
        {"resume", [](Draft& d, const Key& k, Value v) {
             d.config.resume_from = path_text("popengine.Engine: " + k, v); }},
    };
    return table;
}

bool walk_only(const std::string& key) {
    return key == "layout" || key == "chaining" || key == "cost" || key == "follow_motion_error";
}

}  // namespace

// None is a keyword's default; the walk's keywords are refused for a benchmark, as the CLI refuses their flags.
ga::Config engine_config(const ProblemSpec& problem, const py::kwargs& keywords) {
    Draft draft;
    if (problem.benchmark) draft.config.acceptable_cost = 0.0;   // as the CLI's default for a benchmark: never stop
    if (problem.benchmark && problem.benchmark->host_cost) draft.config.oversample = 1;   // the one it takes
    for (auto [name, value] : keywords) {
        const std::string key = name.cast<std::string>();
        if (value.is_none()) continue;   // the default, as popengine.ga takes it
        const auto& table = setters();
        const auto entry = std::find_if(table.begin(), table.end(), [&](const auto& e) { return e.first == key; });
        if (entry == table.end())
            throw py::type_error("popengine.Engine: unknown keyword '" + key + "' (help(popengine.Engine) lists them)");
        if (problem.benchmark && walk_only(key))
            throw py::value_error("popengine.Engine: " + key + " is the walk's, not " + problem.name + "'s");
        entry->second(draft, key, value);
    }
    draft.config.settings.clear();
    for (ga::Pairing pairing : draft.pairings)
        for (ga::Mating mating : draft.matings) draft.config.settings.push_back({pairing, mating});
    draft.config.validate();
    return draft.config;
}

}  // namespace pe::python
