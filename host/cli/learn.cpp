// `popengine learn`, the main job: learns the reference walk with the GA (the paper's settings) and with QL on
// the best available backend, and writes a results folder: learned BVH files, reference-vs-learned values, the
// error per iteration (the paper's Figure 8) as CSV and SVG, a filmstrip and a looping animation of the
// skeletons, and a summary.
#include <unistd.h>

#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "backend.hpp"
#include "cli/commands.hpp"
#include "cli/common_flags.hpp"
#include "cli/ga_output.hpp"
#include "cli/json.hpp"
#include "cli/output_paths.hpp"
#include "errors.hpp"
#include "ga/ga.hpp"
#include "motion/bvh.hpp"
#include "ql/ql.hpp"
#include "report/svg.hpp"

namespace pe::cli {
namespace {

// Progress on one redrawn line where stderr is a terminal, plain lines otherwise.
class ProgressBar {
public:
    ProgressBar() : terminal_(isatty(STDERR_FILENO) == 1) {}
    void show(const std::string& what, std::uint32_t done, std::uint32_t total, const std::string& detail) {
        if (!terminal_) {
            if (done == total || done % 10 == 0) std::cerr << what << " " << done << "/" << total << " " << detail << "\n";
            return;
        }
        const int width = 30;
        const int filled = total ? int(double(done) / total * width) : width;
        std::cerr << "\r" << what << " [" << std::string(filled, '#') << std::string(width - filled, ' ') << "] " << done
                  << "/" << total << " " << detail << "\033[K" << (done == total ? "\n" : "") << std::flush;
    }

private:
    bool terminal_;
};

void write_text(const std::string& path, const std::string& text) {
    motion::write_file_atomically(path, [&](std::ostream& out) { out << text; });
}

double mean_abs_difference(const motion::Reference& a, const motion::Reference& b) {
    double sum = 0;
    for (std::size_t i = 0; i < a.values.size(); ++i) sum += std::abs(a.values[i] - b.values[i]);
    return sum / double(a.values.size());
}

std::vector<Flag> learn_flags() {
    using Kind = Flag::Kind;
    return {
        {"ql-characters", Kind::integer, "100", "QL: characters learning at once (the best one is reported)", 1, 1e8},
        {"ql-iterations", Kind::integer, "20", "QL: iterations (the paper: 20)", 1, 1e6},
        {"ql-steps", Kind::integer, "40", "QL: steps per iteration (the paper: 20 or 40)", 1, 1e6},
        {"out", Kind::text, "results", "the results folder, replaced whole when the run succeeds (only a new, empty or earlier results folder)"},
    };
}

}  // namespace

int run_learn(int argc, char** argv) {
    Flags flags("learn", "The main job: learn a walk with the GA and with QL, write a results folder.",
                join_flags(learn_flags(), ga_config_flags(), reference_flags(), backend_flags()));
    flags.parse(argc, argv, 2);
    if (flags.help_requested()) {
        std::cout << flags.help();
        return 0;
    }
    ga::Config ga_config = ga_config_from(flags);
    ga_config.follow_motion_error = true;
    ql::Config ql_config;
    ql_config.characters = std::uint32_t(flags.integer("ql-characters"));
    ql_config.iterations = std::uint32_t(flags.integer("ql-iterations"));
    ql_config.steps = std::uint32_t(flags.integer("ql-steps"));
    ql_config.seed = ga_config.seed;
    ql_config.validate();

    // Before any work: the results folder neither is nor holds an input, and popengine may replace it.
    const outputs::NamedPath out{"--out", flags.text("out")};
    outputs::check_paths("learn", reference_inputs(flags), {{out, true}});
    outputs::ResultsFolder folder("learn", out);
    const LoadedReference loaded = load_reference(flags);
    const motion::Reference& reference = loaded.reference;
    auto backend = backend_from(flags);
    std::cout << "reference " << loaded.source << ": " << reference.frames << " frames x " << reference.transforms()
              << " transformations; backend " << backend->name() << " (" << backend->device_description() << ")\n";
    if (!loaded.clip.joints.empty())
        std::cout << "cycle rows " << loaded.spec.cycle_start_row << " to " << loaded.spec.cycle_end_row << " ("
                  << loaded.cycle_method << "); channels " << loaded.channels_method
                  << (loaded.spec.drop_first_row ? "; row 0 is a T-pose, not sampled" : "") << "\n";

    std::cout.flush();   // the progress goes to stderr: keep the two in order on a shared terminal or pipe
    ProgressBar bar;
    const std::uint32_t populations = std::uint32_t(ga_config.settings.size() * ga_config.trials) *
                                      (ga_config.layout == ga::Layout::clustered ? reference.frames : 1);
    const ga::Result ga_result = ga::run(*backend, reference, ga_config, [&](std::uint32_t generation, std::uint32_t running) {
        // Every population may stop before MI: the bar is full once none runs.
        const std::uint32_t done = running == 0 ? ga_config.max_generations : generation;
        bar.show("GA generation", done, ga_config.max_generations,
                 std::to_string(running) + " of " + std::to_string(populations) + " populations running");
    });
    const ga::TrialResult& ga_trial = ga_result.trials.front();
    const std::string ql_learners =
        std::to_string(ql_config.characters) + " characters x " + std::to_string(reference.transforms()) + " learners";
    bar.show("QL iteration", 0, ql_config.iterations, ql_learners);
    const ql::Result ql_result = ql::run(*backend, reference, ql_config, [&](std::uint32_t done) {
        bar.show("QL iteration", done, ql_config.iterations, ql_learners);
    });
    const motion::Reference ql_motion = ql_result.motion(reference, ql_result.best_character);

    // Learned values, curves and pictures.
    motion::write_reference_csv_file(folder.file("reference.csv"), reference);
    motion::write_reference_csv_file(folder.file("ga_learned.csv"), ga_trial.learned);
    motion::write_reference_csv_file(folder.file("ql_learned.csv"), ql_motion);
    motion::write_file_atomically(folder.file("reference_vs_learned.csv"), [&](std::ostream& out) {
        out << "frame,channel,reference,ga,ql\n" << std::setprecision(9);
        for (std::uint32_t f = 0; f < reference.frames; ++f)
            for (std::uint32_t t = 0; t < reference.transforms(); ++t) {
                out << f << "," << reference.channels[t] << "," << reference.value(f, t) << "," << ga_trial.learned.value(f, t)
                    << "," << ql_motion.value(f, t) << "\n";
            }
    });
    // Iteration i: the GA after generation i (0 = the initial population), QL after iteration i.
    motion::write_file_atomically(folder.file("error_per_iteration.csv"), [&](std::ostream& out) {
        out << "iteration,ga_motion_error,ql_error_mean,ql_error_min,ql_error_max\n" << std::setprecision(9);
        const std::size_t rows = std::max(ga_trial.motion_error_curve.size(), std::size_t(ql_result.iterations) + 1);
        for (std::size_t i = 0; i < rows; ++i) {
            out << i << ",";
            if (i < ga_trial.motion_error_curve.size()) out << ga_trial.motion_error_curve[i];
            out << ",";
            if (i >= 1 && i <= ql_result.iterations) {
                out << ql_result.error_mean[i - 1] << "," << ql_result.error_min[i - 1] << "," << ql_result.error_max[i - 1];
            } else {
                out << ",,";
            }
            out << "\n";
        }
    });
    std::vector<double> ga_curve(ga_trial.motion_error_curve.begin(), ga_trial.motion_error_curve.end());
    std::vector<double> ql_curve = {std::numeric_limits<double>::quiet_NaN()};
    ql_curve.insert(ql_curve.end(), ql_result.error_mean.begin(), ql_result.error_mean.end());
    std::vector<double> ql_best_curve = {std::numeric_limits<double>::quiet_NaN()};
    for (std::uint32_t i = 0; i < ql_result.iterations; ++i) {
        ql_best_curve.push_back(ql_result.character_errors[std::size_t(i) * ql_result.characters + ql_result.best_character]);
    }
    write_text(folder.file("error_per_iteration.svg"),
               report::line_chart_svg("Error per iteration (" + loaded.source + ")", "iteration (GA: generation)",
                                      "mean |learned - original|",
                                      {{"GA, best chromosomes", "#1f77b4", ga_curve},
                                       {"QL, mean of characters", "#ff7f0e", ql_curve},
                                       {"QL, best character", "#d62728", ql_best_curve}}));

    std::vector<std::string> written = {"reference.csv", "ga_learned.csv", "ql_learned.csv", "reference_vs_learned.csv",
                                        "error_per_iteration.csv", "error_per_iteration.svg"};
    if (!loaded.clip.joints.empty()) {
        const motion::Clip reference_clip = motion::apply_learned(loaded.clip, loaded.spec, reference);
        const motion::Clip ga_clip = motion::apply_learned(loaded.clip, loaded.spec, ga_trial.learned);
        const motion::Clip ql_clip = motion::apply_learned(loaded.clip, loaded.spec, ql_motion);
        motion::write_bvh_file(folder.file("reference_cycle.bvh"), reference_clip);
        motion::write_bvh_file(folder.file("ga_learned.bvh"), ga_clip);
        motion::write_bvh_file(folder.file("ql_learned.bvh"), ql_clip);
        std::vector<std::uint32_t> frames;
        for (std::uint32_t f = 0; f < reference.frames; f += std::max(1u, reference.frames / 6)) frames.push_back(f);
        const std::vector<report::FilmstripRow> clips = {
            {"reference", "#444444", &reference_clip}, {"GA", "#1f77b4", &ga_clip}, {"QL", "#ff7f0e", &ql_clip}};
        const report::View view = loaded.gait ? report::View{loaded.gait->up, loaded.gait->forward} : report::View{};
        write_text(folder.file("filmstrip.svg"),
                   report::filmstrip_svg("Reference and learned walks over the cycle", clips, frames, view));
        write_text(folder.file("preview.svg"),
                   report::animated_svg("Reference and learned walks, looping (open in a browser)", clips, view));
        written.insert(written.end(),
                       {"reference_cycle.bvh", "ga_learned.bvh", "ql_learned.bvh", "filmstrip.svg", "preview.svg"});
    }

    const double ga_error = ga_trial.motion_error;
    const double ql_error = mean_abs_difference(ql_motion, reference);
    Json summary;
    summary["reference"] = loaded.source;
    summary["frames"] = reference.frames;
    summary["channels"] = reference.channels;
    if (!loaded.clip.joints.empty()) summary["cycle"] = cycle_json(loaded);
    summary["backend"] = backend->name();
    summary["device"] = backend->device_description();
    summary["ga"] = {
        {"pairing", ga::to_string(ga_trial.setting.pairing)},
        {"mating", ga::to_string(ga_trial.setting.mating)},
        {"layout", ga::to_string(ga_config.layout)},
        {"population", ga_config.population},
        {"max_generations", ga_config.max_generations},
        {"acceptable_cost", ga_config.acceptable_cost},
        {"steps", ga_trial.steps},
        {"cost", exact_float(ga_trial.cost)},
        {"motion_error", exact_float(ga_trial.motion_error)},
        {"seconds", ga_result.seconds},
        {"evaluations", ga_result.evaluations},
        {"motion_error_curve", exact_floats(ga_trial.motion_error_curve)},
    };
    summary["ql"] = {
        {"characters", ql_config.characters},
        {"iterations", ql_config.iterations},
        {"steps", ql_config.steps},
        {"best_character", ql_result.best_character},
        {"motion_error", ql_error},
        {"seconds", ql_result.learn_seconds},
        {"q_updates", ql_result.q_updates},
        {"error_mean", ql_result.error_mean},
    };
    summary["files"] = written;
    motion::write_file_atomically(folder.file("summary.json"), [&](std::ostream& out) { write_json(out, summary); });
    written.push_back("summary.json");
    folder.commit();

    std::cout << std::fixed << std::setprecision(3) << "\n"
              << std::left << std::setw(34) << "controller" << std::right << std::setw(12) << "iterations" << std::setw(14)
              << "motion error" << std::setw(12) << "seconds" << "\n"
              << std::left << std::setw(34)
              << ("GA " + ga::to_string(ga_trial.setting.pairing) + "/" + ga::to_string(ga_trial.setting.mating) + ", N=" +
                  std::to_string(ga_config.population))
              << std::right << std::setw(12) << ga_trial.steps << std::setw(14) << ga_error << std::setw(12) << ga_result.seconds
              << "\n"
              << std::left << std::setw(34)
              << ("QL best of " + std::to_string(ql_config.characters) + ", " + std::to_string(ql_config.steps) + " steps")
              << std::right << std::setw(12) << ql_config.iterations << std::setw(14) << ql_error << std::setw(12)
              << ql_result.learn_seconds << "\n"
              << "backend: " << backend->name() << " (" << backend->device_description() << ")\n"
              << "motion error: mean |learned - original| over " << reference.frames << " frames x " << reference.transforms()
              << " channels (" << reference.channels.front() << " ... in the file's units and degrees)\n"
              << "wrote " << flags.text("out") << "/: ";
    for (std::size_t i = 0; i < written.size(); ++i) std::cout << (i ? ", " : "") << written[i];
    std::cout << "\n";
    return 0;
}

}  // namespace pe::cli
