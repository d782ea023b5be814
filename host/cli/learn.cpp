// `popengine learn`, the main job: learns the reference walk with the GA (the paper's settings) and with QL on
// the best available backend, and writes a results folder: learned BVH files, reference-vs-learned values, the
// error per iteration (the paper's Figure 8) as CSV and SVG, a filmstrip and a looping animation of the
// skeletons, and a summary.
#include <unistd.h>

#include <fstream>
#include <iomanip>
#include <iostream>
#include <numeric>
#include <sstream>

#include "backend.hpp"
#include "cli/commands.hpp"
#include "cli/common_flags.hpp"
#include "cli/ga_output.hpp"
#include "cli/json.hpp"
#include "cli/learn_outcome.hpp"
#include "cli/output_paths.hpp"
#include "errors.hpp"
#include "ga/ga.hpp"
#include "motion/bvh.hpp"
#include "motion/loop.hpp"
#include "printable.hpp"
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

std::vector<Flag> learn_flags() {
    using Kind = Flag::Kind;
    return {
        {"runs", Kind::integer, "25", "independent runs of each controller: GA trials and QL characters (the best and the mean are reported)", 1, 1e6},
        {"ql-iterations", Kind::integer, "100", "QL: iterations (the paper: 20; learn: as many as the GA's MI generations)", 1, 1e6},
        {"ql-steps", Kind::integer, "40", "QL: steps per iteration (the paper: 20 or 40)", 1, 1e6},
        {"out", Kind::text, "results", "the results folder, replaced whole when the run succeeds (only a new, empty or earlier results folder; "
         "a character device such as /dev/null takes every file, to discard them)"},
    };
}

// learn runs one GA setting with --runs trials, so that both controllers have as many runs.
void check_ga_flags(const Flags& flags, const ga::Config& config) {
    if (flags.given("trials"))
        throw InputError("popengine learn: --trials is --runs here (the GA's trials and QL's characters alike)");
    if (config.settings.size() != 1)
        throw InputError("popengine learn: learns with one GA setting (one --pairing and one --mating); popengine ga "
                         "runs several");
}

// Figure 8: per iteration, each controller's lowest and mean error over its runs, as the mean |learned -
// original| and as the paper's sum over every frame and channel (the mean x frames x channels).
void write_error_per_iteration(const outputs::ResultsFolder& folder, const std::string& source,
                               const motion::Reference& reference, const Outcome& ga, const Outcome& ql) {
    const double values = double(reference.frames) * reference.transforms();
    const std::size_t rows = std::max(ga.curve_first + ga.curve_best.size(), ql.curve_first + ql.curve_best.size());
    const auto cell = [](std::ostream& out, const Outcome& outcome, const std::vector<double>& curve, std::size_t i, double scale) {
        out << ",";
        if (i >= outcome.curve_first && i - outcome.curve_first < curve.size()) out << curve[i - outcome.curve_first] * scale;
    };
    motion::write_file_atomically(folder.file("error_per_iteration.csv"), [&](std::ostream& out) {
        out << "iteration,ga_error_best,ga_error_mean,ql_error_best,ql_error_mean,ga_sum_best,ga_sum_mean,ql_sum_best,"
               "ql_sum_mean\n"
            << std::setprecision(9);
        for (std::size_t i = 0; i < rows; ++i) {
            out << i;
            for (double scale : {1.0, values}) {
                for (const Outcome* outcome : {&ga, &ql}) {
                    cell(out, *outcome, outcome->curve_best, i, scale);
                    cell(out, *outcome, outcome->curve_mean, i, scale);
                }
            }
            out << "\n";
        }
    });
    const auto scaled = [](std::vector<double> curve, double scale) {
        for (double& v : curve) v *= scale;
        return curve;
    };
    const auto chart = [&](const std::string& what, double scale) {
        return report::line_chart_svg(what + " per iteration (" + source + ")", "iteration (GA: generation)", what,
                                      {{"GA, mean of trials", "#1f77b4", scaled(ga.charted(ga.curve_mean), scale)},
                                       {"GA, best trial", "#17becf", scaled(ga.charted(ga.curve_best), scale)},
                                       {"QL, mean of characters", "#ff7f0e", scaled(ql.charted(ql.curve_mean), scale)},
                                       {"QL, best character", "#d62728", scaled(ql.charted(ql.curve_best), scale)}});
    };
    write_text(folder.file("error_per_iteration.svg"),
               report::stacked_charts_svg({chart("mean |learned - original|", 1.0),
                                           chart("sum |learned - original| (the paper's)", values)}));
}

// |step| / normal, where a channel that never moves (normal 0, learned only after a warning) counts its step in
// its own units: a ratio, never an infinity.
double in_normal_steps(float step, float normal) { return std::abs(step) / (normal > 0 ? normal : 1.0f); }

// The closing steps of a written clip before and after its loop was closed, in the channels' units and in
// normal steps (the reference's largest |increment| of that channel).
Json closure_json(const motion::Reference& reference, const motion::Reference& learned, const motion::Reference& closed,
                  const motion::LoopTarget& target) {
    const auto in_steps = [&](const std::vector<float>& steps) {
        std::vector<double> ratios;
        for (std::size_t t = 0; t < steps.size(); ++t) ratios.push_back(in_normal_steps(steps[t], target.normal_step[t]));
        return ratios;
    };
    const std::vector<float> before = motion::closing_steps(learned, target), after = motion::closing_steps(closed, target);
    return {{"closing_step_before", exact_floats(before)},
            {"closing_step_after", exact_floats(after)},
            {"before_in_normal_steps", in_steps(before)},
            {"after_in_normal_steps", in_steps(after)},
            {"motion_error_before", mean_abs_difference(learned, reference)},
            {"motion_error_after", mean_abs_difference(closed, reference)}};
}

Json outcome_json(const Outcome& outcome) {
    return {{"runs", outcome.final_errors.size()},
            {"motion_error_best", outcome.best()},
            {"motion_error_mean", outcome.mean()},
            {"motion_error", "of the clips as written against the reference as written (reference_cycle.bvh), loops "
                             "closed alike; *_before_closure: before the closure, against the reference"},
            {"motion_error_best_before_closure", outcome.open_best()},
            {"best_run", outcome.best_run},
            {"final_errors", outcome.final_errors},
            {"final_errors_before_closure", outcome.open_errors},
            {"iterations_unit", outcome.unit},
            {"error_curve_first_iteration", outcome.curve_first},
            {"budget_error_terms_per_run", outcome.terms_per_run},
            {"budget", outcome.budget},
            {"error_curve_best", outcome.curve_best},
            {"error_curve_mean", outcome.curve_mean},
            {"seconds", outcome.seconds}};
}

// The largest closing step of a clip in normal steps, and its channel, for the printed line.
std::string worst_seam(const motion::Reference& motion, const motion::LoopTarget& target) {
    const std::vector<float> steps = motion::closing_steps(motion, target);
    std::size_t worst = 0;
    for (std::size_t t = 1; t < steps.size(); ++t)
        if (in_normal_steps(steps[t], target.normal_step[t]) > in_normal_steps(steps[worst], target.normal_step[worst])) worst = t;
    std::ostringstream text;
    text << std::fixed << std::setprecision(2) << in_normal_steps(steps[worst], target.normal_step[worst]) << " normal steps ("
         << printable(motion.channels[worst]) << ")";
    return text.str();
}

}  // namespace

// popengine ga's flags, but the main job chains on the learned pose: the one that does not drift.
std::vector<Flag> learn_ga_flags() {
    std::vector<Flag> flags = ga_config_flags();
    for (Flag& flag : flags) {
        if (flag.name == "chaining") flag.default_value = "learned";
        // AC sums file units and degrees, so no one value means "fits" on every rig: learn runs to MI, whose clips
        // keep their stance feet planted; the paper's 1.5 stays where its experiments are reproduced (bench/).
        if (flag.name == "ac") {
            flag.default_value = "0";
            flag.help = "acceptable cost AC: a population stops below it (learn: 0, every population runs MI "
                        "generations; the paper's 1.5 is in mixed units)";
        }
    }
    return flags;
}

std::vector<Flag> learn_command_flags() {
    return join_flags(learn_flags(), learn_ga_flags(), reference_flags(), backend_flags());
}

int run_learn(int argc, char** argv) {
    Flags flags("learn", "The main job: learn a walk with the GA and with QL, write a results folder.", learn_command_flags());
    flags.parse(argc, argv, 2);
    if (flags.help_requested()) {
        std::cout << flags.help();
        return 0;
    }
    const std::uint32_t runs = std::uint32_t(flags.integer("runs"));
    ga::Config ga_config = ga_config_from(flags);
    check_ga_flags(flags, ga_config);
    ga_config.trials = runs;
    ga_config.follow_motion_error = true;
    ql::Config ql_config;
    ql_config.characters = runs;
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
    const std::string ql_learners =
        std::to_string(ql_config.characters) + " characters x " + std::to_string(reference.transforms()) + " learners";
    bar.show("QL iteration", 0, ql_config.iterations, ql_learners);
    const ql::Result ql_result = ql::run(*backend, reference, ql_config, [&](std::uint32_t done) {
        bar.show("QL iteration", done, ql_config.iterations, ql_learners);
    });
    // The best run of each controller, its loop closed (motion/loop.hpp says how and why), is what is written.
    const motion::LoopTarget loop = motion::loop_target(
        reference, loaded.clip.joints.empty() ? std::vector<float>{} : motion::cycle_end_pose(loaded.clip, loaded.spec));
    const Closed closed{loop, motion::close_loop(reference, loop)};
    const Outcome ga = ga_outcome(ga_config, ga_result, reference, closed);
    const Outcome ql = ql_outcome(ql_config, ql_result, reference, closed);
    const EqualBudget equal = equal_budget(ga_config, reference, ga, ql);
    const motion::Reference& ga_learned = ga_result.trials[ga.best_run].learned;
    const motion::Reference ql_learned = ql_result.motion(reference, ql.best_run);
    const motion::Reference ga_motion = motion::close_loop(ga_learned, loop);
    const motion::Reference ql_motion = motion::close_loop(ql_learned, loop);

    // Learned values, curves and pictures.
    motion::write_reference_csv_file(folder.file("reference.csv"), reference);
    motion::write_reference_csv_file(folder.file("ga_learned.csv"), ga_motion);
    motion::write_reference_csv_file(folder.file("ql_learned.csv"), ql_motion);
    motion::write_file_atomically(folder.file("reference_vs_learned.csv"), [&](std::ostream& out) {
        out << "frame,channel,reference,ga,ql\n" << std::setprecision(9);
        for (std::uint32_t f = 0; f < reference.frames; ++f)
            for (std::uint32_t t = 0; t < reference.transforms(); ++t) {
                out << f << "," << reference.channels[t] << "," << reference.value(f, t) << "," << ga_motion.value(f, t)
                    << "," << ql_motion.value(f, t) << "\n";
            }
    });
    write_error_per_iteration(folder, loaded.source, reference, ga, ql);

    std::vector<std::string> written = {"reference.csv", "ga_learned.csv", "ql_learned.csv", "reference_vs_learned.csv",
                                        "error_per_iteration.csv", "error_per_iteration.svg"};
    if (!loaded.clip.joints.empty()) {
        // The BVHs play at the source's frame rate; the filmstrip shows the learned frames themselves.
        const motion::Reference& reference_motion = closed.reference;
        const auto at_source_rate = [&](const motion::Reference& motion) {
            return motion::apply_learned_at_source_rate(loaded.clip, loaded.spec, motion, loop.displacement);
        };
        const motion::Clip reference_clip = at_source_rate(reference_motion);
        const motion::Clip ga_clip = at_source_rate(ga_motion);
        const motion::Clip ql_clip = at_source_rate(ql_motion);
        motion::write_bvh_file(folder.file("reference_cycle.bvh"), reference_clip);
        motion::write_bvh_file(folder.file("ga_learned.bvh"), ga_clip);
        motion::write_bvh_file(folder.file("ql_learned.bvh"), ql_clip);
        const motion::Clip reference_frames = motion::apply_learned(loaded.clip, loaded.spec, reference_motion);
        const motion::Clip ga_frames = motion::apply_learned(loaded.clip, loaded.spec, ga_motion);
        const motion::Clip ql_frames = motion::apply_learned(loaded.clip, loaded.spec, ql_motion);
        std::vector<std::uint32_t> frames;
        for (std::uint32_t f = 0; f < reference.frames; f += std::max(1u, reference.frames / 6)) frames.push_back(f);
        const report::View view = loaded.gait ? report::View{loaded.gait->up, loaded.gait->forward, loaded.gait->legs.pelvis}
                                              : report::View{};
        write_text(folder.file("filmstrip.svg"),
                   report::filmstrip_svg("Reference and learned walks over the cycle",
                                         {{"reference", "#444444", &reference_frames}, {"GA", "#1f77b4", &ga_frames},
                                          {"QL", "#ff7f0e", &ql_frames}},
                                         frames, view));
        write_text(folder.file("preview.svg"),
                   report::animated_svg("Reference and learned walks, looping (open in a browser)",
                                        {{"reference", "#444444", &reference_clip}, {"GA", "#1f77b4", &ga_clip},
                                         {"QL", "#ff7f0e", &ql_clip}},
                                        view));
        written.insert(written.end(),
                       {"reference_cycle.bvh", "ga_learned.bvh", "ql_learned.bvh", "filmstrip.svg", "preview.svg"});
    }

    const ga::TrialResult& ga_trial = ga_result.trials[ga.best_run];
    Json summary;
    summary["reference"] = loaded.source;
    summary["frames"] = reference.frames;
    summary["channels"] = reference.channels;
    if (!loaded.clip.joints.empty()) summary["cycle"] = cycle_json(loaded);
    summary["backend"] = backend->name();
    summary["device"] = backend->device_description();
    summary["runs"] = runs;
    summary["budget"] = "error terms per run: one |learned - original| of one channel at one frame, what a GA cost "
                        "and a QL reward are made of";
    summary["ga"] = outcome_json(ga);
    summary["ga"].update({
        {"pairing", ga::to_string(ga_trial.setting.pairing)},
        {"mating", ga::to_string(ga_trial.setting.mating)},
        {"layout", ga::to_string(ga_config.layout)},
        {"chaining", ga::to_string(ga_config.chaining)},
        {"population", ga_config.population},
        {"max_generations", ga_config.max_generations},
        {"acceptable_cost", ga_config.acceptable_cost},
        {"best_run_steps", ga_trial.steps},
        {"best_run_cost", exact_float(ga_trial.cost)},
        {"best_run_motion_error_curve", exact_floats(ga_trial.motion_error_curve)},
        {"evaluations", ga_result.evaluations},
    });
    summary["ql"] = outcome_json(ql);
    summary["ql"].update({{"iterations", ql_config.iterations}, {"steps", ql_config.steps}, {"q_updates", ql_result.q_updates}});
    summary["equal_budget"] = {{"error_terms_per_run", equal.budget},
                               {"ga_initial_error_terms_per_run", equal.initial_terms},
                               {"ga_generation", equal.generation ? Json(*equal.generation) : Json("none")}};
    if (equal.generation)
        summary["equal_budget"].update({{"ga_error_best_before_closure", ga.curve_best[*equal.generation]},
                                        {"ga_error_mean_before_closure", ga.curve_mean[*equal.generation]}});
    summary["loop_closure"] = {
        {"method", "final correction: each channel's closing step (frame 0 + carried displacement - frame F-1) made "
                   "the recorded one (sample F - frame F-1) by shifting frame f by residual x (f / (F-1) - 1/2), which "
                   "averages zero over the frames"},
        {"end_pose", loaded.clip.joints.empty() ? "continued from the reference's last step" : "sample F of the clip"},
        {"written", "the learned clips and reference_cycle.bvh, closed alike; reference.csv is the reference learned"},
        {"reference_moved", mean_abs_difference(closed.reference, reference)},
        {"carried", loop.carried},
        {"displacement", exact_floats(loop.displacement)},
        {"recorded_step", exact_floats(loop.recorded_step)},
        {"normal_step", exact_floats(loop.normal_step)},
        {"ga", closure_json(reference, ga_learned, ga_motion, loop)},
        {"ql", closure_json(reference, ql_learned, ql_motion, loop)},
    };
    summary["files"] = written;
    motion::write_file_atomically(folder.file("summary.json"), [&](std::ostream& out) { write_json(out, summary); });
    written.push_back("summary.json");
    folder.commit();

    print_table(ga, ql, equal, runs);
    std::cout << "loop closed on the written best runs: GA's seam was " << worst_seam(ga_learned, loop) << ", QL's "
              << worst_seam(ql_learned, loop) << "; now each steps as the recorded walk does into its next cycle\n"
              << "backend: " << backend->name() << " (" << backend->device_description() << ")\n"
              << "motion error: mean |learned - original| over " << reference.frames << " frames x " << reference.transforms()
              << " channels (" << printable(reference.channels.front()) << " ... in the file's units and degrees)\n"
              << (folder.discards() ? "discarded (--out is a device): " : "wrote " + flags.text("out") + "/: ");
    for (std::size_t i = 0; i < written.size(); ++i) std::cout << (i ? ", " : "") << written[i];
    std::cout << "\n";
    return 0;
}

}  // namespace pe::cli
