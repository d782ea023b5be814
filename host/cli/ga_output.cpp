#include "ga_output.hpp"

#include <cmath>
#include <iomanip>

#include "json.hpp"
#include "../motion/bvh.hpp"

namespace pe::cli {
namespace {

// Euclidean distance from a trial's best chromosome to the benchmark's optimum.
double distance_to_optimum(const ga::TrialResult& trial, const ga::Benchmark& benchmark) {
    double squares = 0;
    for (float gene : trial.best_genes) squares += (double(gene) - benchmark.optimum) * (double(gene) - benchmark.optimum);
    return std::sqrt(squares);
}

// Per setting, its trials' mean distance to the optimum.
std::vector<double> mean_distances(const ga::Result& result, const ga::Config& config, const ga::Benchmark& benchmark) {
    std::vector<double> distances(config.settings.size(), 0.0);
    for (std::size_t i = 0; i < result.trials.size(); ++i) {
        distances[i / config.trials] += distance_to_optimum(result.trials[i], benchmark) / config.trials;
    }
    return distances;
}

// The run's seconds outside every backend op call: what the host did itself.
double rest_seconds(const OpTimes& op_times, double run_seconds) {
    double inside = 0;
    for (const OpTime& op : op_times.ops) inside += op.host_seconds;
    return run_seconds - inside;
}

}  // namespace

Json op_seconds_json(const OpTimes& op_times, double run_seconds) {
    Json json = {{"clock", op_times.clock}};
    for (std::size_t i = 0; i < kOpCount; ++i) {
        const OpTime& op = op_times.ops[i];
        if (op.calls == 0) continue;
        json[to_string(Op(i))] = {{"calls", op.calls}, {"seconds", op.seconds}, {"host_seconds", op.host_seconds}};
    }
    json["rest_seconds"] = rest_seconds(op_times, run_seconds);
    return json;
}

void print_op_profile(std::ostream& out, const OpTimes& op_times, double run_seconds) {
    out << "profile (op clock: " << op_times.clock << "; host ms: wall time inside the calls)\n"
        << std::left << std::setw(10) << "op" << std::right << std::setw(8) << "calls" << std::setw(12) << "total ms"
        << std::setw(12) << "ms/call" << std::setw(12) << "host ms" << std::setw(8) << "share" << "\n"
        << std::fixed;
    auto share = [&](double seconds) { return run_seconds > 0 ? 100.0 * seconds / run_seconds : 0.0; };
    for (std::size_t i = 0; i < kOpCount; ++i) {
        const OpTime& op = op_times.ops[i];
        if (op.calls == 0) continue;
        out << std::left << std::setw(10) << to_string(Op(i)) << std::right << std::setw(8) << op.calls
            << std::setprecision(3) << std::setw(12) << op.seconds * 1e3 << std::setw(12)
            << op.seconds * 1e3 / double(op.calls) << std::setw(12) << op.host_seconds * 1e3 << std::setprecision(1)
            << std::setw(7) << share(op.seconds) << "%\n";
    }
    const double rest = rest_seconds(op_times, run_seconds);
    out << std::left << std::setw(10) << "rest" << std::right << std::setw(8) << "-" << std::setprecision(3)
        << std::setw(12) << rest * 1e3 << std::setw(12) << "-" << std::setw(12) << "-" << std::setprecision(1)
        << std::setw(7) << share(rest) << "%   (run less the host ms: set-up, ranking, pairing)\n"
        << std::left << std::setw(10) << "run" << std::right << std::setw(8) << "-" << std::setprecision(3)
        << std::setw(12) << run_seconds * 1e3 << "\n";
    out.unsetf(std::ios::fixed);
}

void print_ga_table(std::ostream& out, const ga::Config& config, const ga::Result& result, const std::string& device,
                    const GaSubject& subject) {
    const ga::Benchmark* benchmark = subject.benchmark;
    if (benchmark) {
        out << "GA on " << benchmark->name << ", G = " << (result.trials.empty() ? 0 : result.trials[0].best_genes.size());
    } else {
        out << "GA, " << ga::to_string(config.layout) << " layout";
    }
    out << ": N = " << config.population << ", MI = " << config.max_generations << ", AC = " << config.acceptable_cost
        << ", " << config.trials << " trial(s) per setting\n"
        << "backend " << result.backend << " (" << device << "): " << std::fixed << std::setprecision(3)
        << result.seconds << " s, " << result.evaluations << " chromosome evaluations\n";
    out << std::left << std::setw(15) << "pairing" << std::setw(11) << "mating" << std::right << std::setw(8) << "steps"
        << std::setw(11) << "cost" << std::setw(15) << (benchmark ? "distance" : "motion error") << "\n";
    const std::vector<double> distances = benchmark ? mean_distances(result, config, *benchmark) : std::vector<double>{};
    const std::vector<ga::SettingSummary> summaries = ga::summarize(result, config);
    for (std::size_t i = 0; i < summaries.size(); ++i) {
        const ga::SettingSummary& s = summaries[i];
        out << std::left << std::setw(15) << ga::to_string(s.setting.pairing) << std::setw(11)
            << ga::to_string(s.setting.mating) << std::right << std::setprecision(2) << std::setw(8) << s.steps
            << std::setprecision(benchmark ? 5 : 2) << std::setw(11) << s.cost << std::setw(15)
            << (benchmark ? distances[i] : s.motion_error) << "\n";
    }
    out.unsetf(std::ios::fixed);
}

void write_ga_json(const std::string& path, const ga::Config& config, const ga::Result& result,
                   const GaSubject& subject, const std::string& device, const OpTimes& op_times) {
    Json json;
    json["config"] = {
        {"population", config.population},
        {"keep_fraction", config.keep_fraction},
        {"oversample", config.oversample},
        {"trials", config.trials},
        {"blend_rate", config.blend_rate < 0 ? Json("per-gene") : Json(exact_float(config.blend_rate))},
        {"mutation_rate", config.mutation_rate},
        {"tournament_size", config.tournament_size},
        {"acceptable_cost", config.acceptable_cost},
        {"max_generations", config.max_generations},
        {"seed", config.seed},
        {"problem", subject.benchmark ? std::string(subject.benchmark->name) : std::string("walk")},
        {"islands", config.islands.islands},
        {"topology", ga::to_string(config.islands.topology)},
        {"replacement", ga::to_string(config.islands.replacement)},
        {"migration_period", config.islands.period},
        {"migrants", config.islands.migrants},
    };
    if (subject.benchmark) {
        json["config"]["genes"] = result.trials.empty() ? 0 : result.trials[0].best_genes.size();
        json["config"]["gene_range"] = exact_float(subject.benchmark->gene_range);
        json["optimum"] = exact_float(subject.benchmark->optimum);
    } else {
        json["config"]["layout"] = ga::to_string(config.layout);
        json["config"]["chaining"] = ga::to_string(config.chaining);
        json["config"]["cost"] = to_string(config.cost);
        json["config"]["reference"] = subject.reference_source;
        json["cycle"] = subject.cycle;
    }
    json["backend"] = result.backend;
    json["device"] = device;
    json["seconds"] = result.seconds;
    json["op_seconds"] = op_seconds_json(op_times, result.seconds);
    json["evaluations"] = result.evaluations;
    json["bytes_to_backend"] = result.bytes_to_backend;
    json["bytes_from_backend"] = result.bytes_from_backend;
    json["migrants_moved"] = result.migrants_moved;
    json["migrants_sent"] = result.migrants_sent;
    json["migrants_received"] = result.migrants_received;
    json["settings"] = Json::array();
    const std::vector<ga::SettingSummary> summaries = ga::summarize(result, config);
    const std::vector<double> distances =
        subject.benchmark ? mean_distances(result, config, *subject.benchmark) : std::vector<double>{};
    for (std::size_t i = 0; i < summaries.size(); ++i) {
        const ga::SettingSummary& s = summaries[i];
        Json setting = {{"pairing", ga::to_string(s.setting.pairing)},
                        {"mating", ga::to_string(s.setting.mating)},
                        {"steps", s.steps},
                        {"cost", s.cost},
                        {"cost_curve", s.cost_curve}};
        if (subject.benchmark) {
            setting["distance"] = distances[i];
        } else {
            setting["motion_error"] = s.motion_error;
        }
        json["settings"].push_back(std::move(setting));
    }
    json["trials"] = Json::array();
    for (const ga::TrialResult& t : result.trials) {
        Json trial = {{"pairing", ga::to_string(t.setting.pairing)},
                      {"mating", ga::to_string(t.setting.mating)},
                      {"trial", t.trial},
                      {"steps", t.steps},
                      {"cost", exact_float(t.cost)},
                      {"cost_curve", exact_floats(t.cost_curve)}};
        if (subject.benchmark) {
            trial["distance"] = distance_to_optimum(t, *subject.benchmark);
            trial["best_genes"] = exact_floats(t.best_genes);
        } else {
            trial["motion_error"] = exact_float(t.motion_error);
        }
        json["trials"].push_back(std::move(trial));
    }
    motion::write_file_atomically(path, [&](std::ostream& out) { write_json(out, json); });
}

}  // namespace pe::cli
