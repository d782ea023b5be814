#include "cli/ga_output.hpp"

#include <iomanip>

#include "cli/json.hpp"
#include "motion/bvh.hpp"

namespace pe::cli {

void print_ga_table(std::ostream& out, const ga::Config& config, const ga::Result& result, const std::string& device) {
    const auto generations = result.evaluations;
    out << "GA, " << ga::to_string(config.layout) << " layout: N = " << config.population << ", MI = " << config.max_generations
        << ", AC = " << config.acceptable_cost << ", " << config.trials << " trial(s) per setting\n"
        << "backend " << result.backend << " (" << device << "): " << std::fixed << std::setprecision(3)
        << result.seconds << " s, " << generations << " chromosome evaluations\n";
    out << std::left << std::setw(15) << "pairing" << std::setw(11) << "mating" << std::right << std::setw(8) << "steps"
        << std::setw(9) << "cost" << std::setw(15) << "motion error" << "\n";
    for (const ga::SettingSummary& s : ga::summarize(result, config)) {
        out << std::left << std::setw(15) << ga::to_string(s.setting.pairing) << std::setw(11)
            << ga::to_string(s.setting.mating) << std::right << std::setprecision(2) << std::setw(8) << s.steps
            << std::setw(9) << s.cost << std::setw(15) << s.motion_error << "\n";
    }
    out.unsetf(std::ios::fixed);
}

void write_ga_json(const std::string& path, const ga::Config& config, const ga::Result& result,
                   const std::string& reference_source, const Json& cycle, const std::string& device) {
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
        {"layout", ga::to_string(config.layout)},
        {"cost", to_string(config.cost)},
        {"seed", config.seed},
        {"reference", reference_source},
        {"islands", config.islands.islands},
        {"topology", ga::to_string(config.islands.topology)},
        {"replacement", ga::to_string(config.islands.replacement)},
        {"migration_period", config.islands.period},
        {"migrants", config.islands.migrants},
    };
    json["cycle"] = cycle;
    json["backend"] = result.backend;
    json["device"] = device;
    json["seconds"] = result.seconds;
    json["evaluations"] = result.evaluations;
    json["bytes_to_backend"] = result.bytes_to_backend;
    json["bytes_from_backend"] = result.bytes_from_backend;
    json["migrants_moved"] = result.migrants_moved;
    json["migrants_sent"] = result.migrants_sent;
    json["migrants_received"] = result.migrants_received;
    json["settings"] = Json::array();
    for (const ga::SettingSummary& s : ga::summarize(result, config)) {
        json["settings"].push_back({{"pairing", ga::to_string(s.setting.pairing)},
                                    {"mating", ga::to_string(s.setting.mating)},
                                    {"steps", s.steps},
                                    {"cost", s.cost},
                                    {"motion_error", s.motion_error},
                                    {"cost_curve", s.cost_curve}});
    }
    json["trials"] = Json::array();
    for (const ga::TrialResult& t : result.trials) {
        json["trials"].push_back({{"pairing", ga::to_string(t.setting.pairing)},
                                  {"mating", ga::to_string(t.setting.mating)},
                                  {"trial", t.trial},
                                  {"steps", t.steps},
                                  {"cost", exact_float(t.cost)},
                                  {"motion_error", exact_float(t.motion_error)},
                                  {"cost_curve", exact_floats(t.cost_curve)}});
    }
    motion::write_file_atomically(path, [&](std::ostream& out) { write_json(out, json); });
}

}  // namespace pe::cli
