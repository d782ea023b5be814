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
                   const std::string& reference_source, const std::string& device) {
    motion::write_file_atomically(path, [&](std::ostream& out) {
        out << std::setprecision(7);
        JsonWriter json(out);
        json.begin_object();
        json.key("config").begin_object();
        json.field("population", config.population).field("keep_fraction", config.keep_fraction);
        json.field("oversample", config.oversample).field("trials", config.trials);
        json.key("blend_rate");
        if (config.blend_rate < 0) json.value("per-gene");
        else json.value(config.blend_rate);
        json.field("mutation_rate", config.mutation_rate).field("tournament_size", config.tournament_size);
        json.field("acceptable_cost", config.acceptable_cost).field("max_generations", config.max_generations);
        json.field("layout", ga::to_string(config.layout)).field("cost", to_string(config.cost));
        json.field("seed", config.seed).field("reference", reference_source);
        json.field("islands", config.islands.islands).field("topology", ga::to_string(config.islands.topology));
        json.field("replacement", ga::to_string(config.islands.replacement));
        json.field("migration_period", config.islands.period).field("migrants", config.islands.migrants);
        json.end_object();
        json.field("backend", result.backend).field("device", device).field("seconds", result.seconds);
        json.field("evaluations", result.evaluations);
        json.field("bytes_to_backend", result.bytes_to_backend).field("bytes_from_backend", result.bytes_from_backend);
        json.field("migrants_moved", result.migrants_moved).field("migrants_sent", result.migrants_sent);
        json.field("migrants_received", result.migrants_received);
        json.key("settings").begin_array();
        for (const ga::SettingSummary& s : ga::summarize(result, config)) {
            json.begin_object();
            json.field("pairing", ga::to_string(s.setting.pairing)).field("mating", ga::to_string(s.setting.mating));
            json.field("steps", s.steps).field("cost", s.cost).field("motion_error", s.motion_error);
            json.field("cost_curve", s.cost_curve);
            json.end_object();
        }
        json.end_array();
        json.key("trials").begin_array();
        for (const ga::TrialResult& t : result.trials) {
            json.begin_object();
            json.field("pairing", ga::to_string(t.setting.pairing)).field("mating", ga::to_string(t.setting.mating));
            json.field("trial", t.trial).field("steps", t.steps).field("cost", t.cost);
            json.field("motion_error", t.motion_error).field("cost_curve", t.cost_curve);
            json.end_object();
        }
        json.end_array();
        json.end_object();
    });
}

}  // namespace pe::cli
