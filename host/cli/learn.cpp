// `popengine learn`, the main job: learns the reference walk with the GA (the paper's settings) and with QL on
// the best available backend, and writes a results folder: learned BVH files, reference-vs-learned values, the
// error per iteration (the paper's Figure 8) as CSV and SVG, a filmstrip and a looping animation of the
// skeletons, and a summary. Here the plan and the run; the report is learn_report.cpp's.
#include <unistd.h>

#include <iostream>

#include "commands.hpp"
#include "ga_output.hpp"
#include "learn.hpp"
#include "../errors.hpp"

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

void print_reference(const LoadedReference& loaded, const Backend& backend) {
    const motion::Reference& reference = loaded.reference;
    std::cout << "reference " << loaded.source << ": " << reference.frames << " frames x " << reference.transforms()
              << " transformations; backend " << backend.name() << " (" << backend.device_description() << ")\n";
    if (!loaded.clip.joints.empty())
        std::cout << "cycle rows " << loaded.spec.cycle_start_row << " to " << loaded.spec.cycle_end_row << " ("
                  << loaded.cycle_method << "); channels " << loaded.channels_method
                  << (loaded.spec.drop_first_row ? "; row 0 is a T-pose, not sampled" : "") << "\n";
}

// Both controllers on the reference, their progress on stderr.
std::pair<ga::Result, ql::Result> run_controllers(Backend& backend, const motion::Reference& reference, const LearnPlan& plan) {
    const ga::Config& ga_config = plan.ga;
    const ql::Config& ql_config = plan.ql;
    std::cout.flush();   // the progress goes to stderr: keep the two in order on a shared terminal or pipe
    ProgressBar bar;
    const std::uint32_t populations = std::uint32_t(ga_config.settings.size() * ga_config.trials) *
                                      (ga_config.layout == ga::Layout::clustered ? reference.frames : 1);
    ga::Result ga_result = ga::run(backend, reference, ga_config, [&](std::uint32_t generation, std::uint32_t running) {
        // Every population may stop before MI: the bar is full once none runs.
        const std::uint32_t done = running == 0 ? ga_config.max_generations : generation;
        bar.show("GA generation", done, ga_config.max_generations,
                 std::to_string(running) + " of " + std::to_string(populations) + " populations running");
    });
    const std::string ql_learners =
        std::to_string(ql_config.characters) + " characters x " + std::to_string(reference.transforms()) + " learners";
    bar.show("QL iteration", 0, ql_config.iterations, ql_learners);
    ql::Result ql_result = ql::run(backend, reference, ql_config, [&](std::uint32_t done) {
        bar.show("QL iteration", done, ql_config.iterations, ql_learners);
    });
    return {std::move(ga_result), std::move(ql_result)};
}

// The loop's end pose: the clip's sample after the cycle, or (a CSV reference) none.
motion::LoopTarget loop_of(const LoadedReference& loaded) {
    return motion::loop_target(loaded.reference, loaded.clip.joints.empty()
                                                     ? std::vector<float>{}
                                                     : motion::cycle_end_pose(loaded.clip, loaded.spec));
}

}  // namespace

LearnRun::LearnRun(const LearnPlan& plan, const LoadedReference& loaded, ga::Result ga_run, ql::Result ql_run)
    : plan(plan), loaded(loaded), ga_result(std::move(ga_run)), ql_result(std::move(ql_run)), loop(loop_of(loaded)),
      closed{loop, motion::close_loop(loaded.reference, loop)},
      ga(ga_outcome(plan.ga, ga_result, loaded.reference, closed)),
      ql(ql_outcome(plan.ql, ql_result, loaded.reference, closed)),
      equal(equal_budget(plan.ga, loaded.reference, ga, ql)),
      ga_learned(ga_result.trials[ga.best_run].learned),
      ql_learned(ql_result.motion(loaded.reference, ql.best_run)),
      ga_motion(motion::close_loop(ga_learned, loop)),
      ql_motion(motion::close_loop(ql_learned, loop)) {}

int run_learn(int argc, char** argv) {
    Flags flags("learn", "The main job: learn a walk with the GA and with QL, write a results folder.", learn_command_flags());
    flags.parse(argc, argv, 2);
    if (flags.help_requested()) {
        std::cout << flags.help();
        return 0;
    }
    const LearnPlan plan = plan_learn(flags);
    // Before any work: the results folder neither is nor holds an input, and popengine may replace it.
    const outputs::NamedPath out{"--out", flags.text("out")};
    outputs::check_paths("learn", reference_inputs(flags), {{out, true}});
    outputs::ResultsFolder folder("learn", out);
    const LoadedReference loaded = load_reference(flags);
    auto backend = backend_from(flags);
    print_reference(loaded, *backend);
    auto [ga_result, ql_result] = run_controllers(*backend, loaded.reference, plan);
    // The best run of each controller, its loop closed (motion/loop.hpp says how and why), is what is written.
    const LearnRun run(plan, loaded, std::move(ga_result), std::move(ql_result));
    std::vector<std::string> written = write_learned_files(folder, run);
    const Json summary = learn_summary(run, *backend, written);
    motion::write_file_atomically(folder.file("summary.json"), [&](std::ostream& out) { write_json(out, summary); });
    written.push_back("summary.json");
    folder.commit();
    print_learn_report(run, *backend, folder, flags.text("out"), written);
    return 0;
}

}  // namespace pe::cli
