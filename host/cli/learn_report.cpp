// popengine learn's report: the results folder's files, summary.json and the printed lines (cli/learn.hpp).
#include <iomanip>
#include <iostream>
#include <sstream>

#include "learn.hpp"
#include "../motion/bvh.hpp"
#include "../printable.hpp"
#include "../report/svg.hpp"

namespace pe::cli {
namespace {

void write_text(const std::string& path, const std::string& text) {
    motion::write_file_atomically(path, [&](std::ostream& out) { out << text; });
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

// The learned values beside the reference's, and the Figure 8 files.
void write_values(const outputs::ResultsFolder& folder, const LearnRun& run) {
    const motion::Reference& reference = run.loaded.reference;
    const motion::Reference& ga_motion = run.ga_motion;
    const motion::Reference& ql_motion = run.ql_motion;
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
    write_error_per_iteration(folder, run.loaded.source, reference, run.ga, run.ql);
}

// From a BVH: the clips as BVH files and the skeletons as pictures.
void write_clips(const outputs::ResultsFolder& folder, const LearnRun& run) {
    const LoadedReference& loaded = run.loaded;
    const motion::Reference& reference = loaded.reference;
    // The BVHs play at the source's frame rate; the filmstrip shows the learned frames themselves.
    const motion::Reference& reference_motion = run.closed.reference;
    const auto at_source_rate = [&](const motion::Reference& motion) {
        return motion::apply_learned_at_source_rate(loaded.clip, loaded.spec, motion, run.loop.displacement);
    };
    const motion::Clip reference_clip = at_source_rate(reference_motion);
    const motion::Clip ga_clip = at_source_rate(run.ga_motion);
    const motion::Clip ql_clip = at_source_rate(run.ql_motion);
    motion::write_bvh_file(folder.file("reference_cycle.bvh"), reference_clip);
    motion::write_bvh_file(folder.file("ga_learned.bvh"), ga_clip);
    motion::write_bvh_file(folder.file("ql_learned.bvh"), ql_clip);
    const motion::Clip reference_frames = motion::apply_learned(loaded.clip, loaded.spec, reference_motion);
    const motion::Clip ga_frames = motion::apply_learned(loaded.clip, loaded.spec, run.ga_motion);
    const motion::Clip ql_frames = motion::apply_learned(loaded.clip, loaded.spec, run.ql_motion);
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
}

}  // namespace

std::vector<std::string> write_learned_files(const outputs::ResultsFolder& folder, const LearnRun& run) {
    write_values(folder, run);
    std::vector<std::string> written = {"reference.csv", "ga_learned.csv", "ql_learned.csv", "reference_vs_learned.csv",
                                        "error_per_iteration.csv", "error_per_iteration.svg"};
    if (!run.loaded.clip.joints.empty()) {
        write_clips(folder, run);
        written.insert(written.end(),
                       {"reference_cycle.bvh", "ga_learned.bvh", "ql_learned.bvh", "filmstrip.svg", "preview.svg"});
    }
    return written;
}

namespace {

// How the best runs' loops were closed, and what it changed.
Json loop_closure_json(const LearnRun& run) {
    const motion::Reference& reference = run.loaded.reference;
    const motion::LoopTarget& loop = run.loop;
    return {
        {"method", "final correction: each channel's closing step (frame 0 + carried displacement - frame F-1) made "
                   "the recorded one (sample F - frame F-1) by shifting frame f by residual x (f / (F-1) - 1/2), which "
                   "averages zero over the frames"},
        {"end_pose", run.loaded.clip.joints.empty() ? "continued from the reference's last step" : "sample F of the clip"},
        {"written", "the learned clips and reference_cycle.bvh, closed alike; reference.csv is the reference learned"},
        {"reference_moved", mean_abs_difference(run.closed.reference, reference)},
        {"carried", loop.carried},
        {"displacement", exact_floats(loop.displacement)},
        {"recorded_step", exact_floats(loop.recorded_step)},
        {"normal_step", exact_floats(loop.normal_step)},
        {"ga", closure_json(reference, run.ga_learned, run.ga_motion, loop)},
        {"ql", closure_json(reference, run.ql_learned, run.ql_motion, loop)},
    };
}

// The GA's part: its outcome, its setting and its best run.
Json ga_json(const LearnRun& run) {
    const ga::Config& ga_config = run.plan.ga;
    const ga::TrialResult& ga_trial = run.ga_result.trials[run.ga.best_run];
    Json json = outcome_json(run.ga);
    json.update({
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
        {"evaluations", run.ga_result.evaluations},
    });
    return json;
}

}  // namespace

Json learn_summary(const LearnRun& run, const Backend& backend, const std::vector<std::string>& written) {
    const LoadedReference& loaded = run.loaded;
    const EqualBudget& equal = run.equal;
    Json summary;
    summary["reference"] = loaded.source;
    summary["frames"] = loaded.reference.frames;
    summary["channels"] = loaded.reference.channels;
    if (!loaded.clip.joints.empty()) summary["cycle"] = cycle_json(loaded);
    summary["backend"] = backend.name();
    summary["device"] = backend.device_description();
    summary["runs"] = run.plan.runs;
    summary["budget"] = "error terms per run: one |learned - original| of one channel at one frame, what a GA cost "
                        "and a QL reward are made of";
    summary["ga"] = ga_json(run);
    summary["ql"] = outcome_json(run.ql);
    summary["ql"].update({{"iterations", run.plan.ql.iterations}, {"steps", run.plan.ql.steps},
                          {"q_updates", run.ql_result.q_updates}});
    summary["equal_budget"] = {{"error_terms_per_run", equal.budget},
                               {"ga_initial_error_terms_per_run", equal.initial_terms},
                               {"ga_generation", equal.generation ? Json(*equal.generation) : Json("none")}};
    if (equal.generation)
        summary["equal_budget"].update({{"ga_error_best_before_closure", run.ga.curve_best[*equal.generation]},
                                        {"ga_error_mean_before_closure", run.ga.curve_mean[*equal.generation]}});
    summary["loop_closure"] = loop_closure_json(run);
    summary["files"] = written;
    return summary;
}

void print_learn_report(const LearnRun& run, const Backend& backend, const outputs::ResultsFolder& folder,
                        const std::string& out, const std::vector<std::string>& written) {
    const motion::Reference& reference = run.loaded.reference;
    print_table(run.ga, run.ql, run.equal, run.plan.runs);
    std::cout << "loop closed on the written best runs: GA's seam was " << worst_seam(run.ga_learned, run.loop) << ", QL's "
              << worst_seam(run.ql_learned, run.loop) << "; now each steps as the recorded walk does into its next cycle\n"
              << "backend: " << backend.name() << " (" << backend.device_description() << ")\n"
              << "motion error: mean |learned - original| over " << reference.frames << " frames x " << reference.transforms()
              << " channels (" << printable(reference.channels.front()) << " ... in the file's units and degrees)\n"
              << (folder.discards() ? "discarded (--out is a device): " : "wrote " + out + "/: ");
    for (std::size_t i = 0; i < written.size(); ++i) std::cout << (i ? ", " : "") << written[i];
    std::cout << "\n";
}

}  // namespace pe::cli
