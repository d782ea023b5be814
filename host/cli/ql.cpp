// `popengine ql`: the paper's Q-learning controller for B characters on a reference motion; writes the
// per-iteration error curves and the best character's greedy motion as CSV.
#include <unistd.h>

#include <filesystem>
#include <iomanip>
#include <iostream>
#include <optional>

#include "../backend.hpp"
#include "../checkpoint_file.hpp"
#include "commands.hpp"
#include "common_flags.hpp"
#include "flags.hpp"
#include "output_paths.hpp"
#include "../errors.hpp"
#include "../motion/bvh.hpp"
#include "../ql/ql.hpp"

namespace pe::cli {
namespace {

motion::Reference reference_from(const Flags& flags, std::string& source) {
    if (!flags.toggle("synthetic")) {
        LoadedReference loaded = load_reference(flags);
        source = loaded.source;
        return loaded.reference;
    }
    if (flags.given("bvh") || flags.given("reference-csv")) {
        throw InputError("popengine ql: --synthetic takes no --bvh or --reference-csv");
    }
    source = "a synthetic walk";
    return ql::synthetic_walk(std::uint32_t(flags.integer("frames")));
}

void write_error_curves(const std::string& path, const ql::Result& result) {
    motion::write_file_atomically(path, [&](std::ostream& out) {
        out << "iteration,mean,min,max\n" << std::setprecision(9);
        for (std::uint32_t i = 0; i < result.iterations; ++i) {
            out << i + 1 << "," << result.error_mean[i] << "," << result.error_min[i] << "," << result.error_max[i] << "\n";
        }
    });
}

void write_q_tables(const std::string& path, const ql::Result& result) {
    motion::write_file_atomically(path, [&](std::ostream& out) {
        out << "character,transform,frame,action,action_value,q\n" << std::setprecision(9);
        for (std::uint32_t c = 0; c < result.characters; ++c)
            for (std::uint32_t t = 0; t < result.transforms; ++t)
                for (std::uint32_t f = 0; f < result.frames; ++f)
                    for (std::uint32_t a = 0; a < result.action_values[t].size(); ++a) {
                        const std::size_t slot = ((std::size_t(c) * result.transforms + t) * result.frames + f) * result.max_actions + a;
                        out << c << "," << t << "," << f << "," << a << "," << result.action_values[t][a] << ","
                            << result.q_tables[slot] << "\n";
                    }
    });
}

// Every path is checked before any work: the results folder, the checkpoint and the checkpoint resumed from.
void check_ql_paths(const Flags& flags, const ql::Config& config) {
    std::vector<outputs::NamedPath> inputs = reference_inputs(flags);
    const std::string& checkpoint = config.checkpoint_path;
    if (!config.resume_from.empty()) {
        if (const auto problem = pe::checkpoint::not_a_checkpoint_file(config.resume_from))
            throw InputError("popengine ql: --resume " + config.resume_from + ": " + *problem);
        // Resuming from the checkpoint being written continues it; any other checkpoint is an input to keep.
        if (checkpoint.empty() || outputs::resolved(config.resume_from) != outputs::resolved(checkpoint))
            inputs.push_back({"--resume", config.resume_from});
    }
    std::vector<outputs::OutputPath> outs;
    if (flags.given("out")) outs.push_back({{"--out", flags.text("out")}, true});
    if (!checkpoint.empty()) outs.push_back({{"--checkpoint", checkpoint}});
    outputs::check_paths("ql", inputs, outs);
    if (checkpoint.empty()) return;
    outputs::check_output_file("ql", {"--checkpoint", checkpoint});
    outputs::sweep_stale_temporaries(checkpoint);
    outputs::SignalCleanup::instance().add_checkpoint(checkpoint, checkpoint);
}

// Each iteration on a terminal (one line, redrawn), every 10th and the last in a log.
void show_progress(std::uint32_t done, std::uint32_t total) {
    static const bool terminal = isatty(STDERR_FILENO) == 1;
    if (terminal) {
        std::cerr << "\rql: iteration " << done << "/" << total << "\033[K" << (done == total ? "\n" : "") << std::flush;
    } else if (done == total || done % 10 == 0) {
        std::cerr << "ql: iteration " << done << "/" << total << "\n";
    }
}

}  // namespace

int run_ql(int argc, char** argv) {
    using Kind = Flag::Kind;
    Flags flags("ql", "The paper's Q-learning controller: B characters, one Watkins Q(lambda) learner per transformation.",
                join_flags(std::vector<Flag>{
                    {"characters", Kind::integer, "1", "B: characters learning at once", 1, 4e9},
                    {"iterations", Kind::integer, "20", "iterations; the greedy error is recorded after each", 1, 1e6},
                    {"steps", Kind::integer, "40", "steps (episodes through every frame) per iteration", 1, 1e6},
                    {"alpha", Kind::real, "0.1", "learning rate", 0, 1, {}, Flag::Ends::open_min},
                    {"gamma", Kind::real, "0.9", "discount", 0, 1, {}, Flag::Ends::open_max},
                    {"lambda", Kind::real, "0.9", "eligibility trace decay", 0, 1},
                    {"epsilon-first", Kind::real, "0.1", "exploration rate of the first iteration", 0, 1},
                    {"epsilon-last", Kind::real, "0", "exploration rate of the last iteration (linear between)", 0, 1},
                    {"trace-cut", Kind::real, "0", "walk traces back only while (gamma*lambda)^k >= this (0: every trace)", 0, 1},
                    {"translation-actions", Kind::integer, "11", "actions of channels ending in 'position'", 2, 1e6},
                    {"rotation-actions", Kind::integer, "40", "actions of every other channel", 2, 1e6},
                    {"seed", Kind::integer, "1", "seed of the exploration's random numbers", 0, 9.2e18},
                    {"synthetic", Kind::toggle, "", "learn a synthetic walk of --frames frames instead of motion capture"},
                    {"out", Kind::text, "", "results folder for errors.csv and greedy_motion.csv (and q_tables.csv), replaced whole "
                     "(a character device such as /dev/null takes every file, to discard them)"},
                    {"q-tables", Kind::toggle, "", "also write every learner's final Q table to q_tables.csv"},
                    {"checkpoint", Kind::text, "", "write the run's state to this file every --checkpoint-every iterations and at the end"},
                    {"checkpoint-every", Kind::integer, "10", "iterations between checkpoints", 1, 1e6},
                    {"resume", Kind::text, "", "continue the run a checkpoint holds (the same flags)"},
                }, reference_flags(), backend_flags()));
    flags.parse(argc, argv, 2);
    if (flags.help_requested()) {
        std::cout << flags.help();
        return 0;
    }
    ql::Config config;
    config.characters = std::uint32_t(flags.integer("characters"));
    config.iterations = std::uint32_t(flags.integer("iterations"));
    config.steps = std::uint32_t(flags.integer("steps"));
    config.alpha = float(flags.real("alpha"));
    config.gamma = float(flags.real("gamma"));
    config.lambda = float(flags.real("lambda"));
    config.epsilon_first = float(flags.real("epsilon-first"));
    config.epsilon_last = float(flags.real("epsilon-last"));
    config.translation_actions = std::uint32_t(flags.integer("translation-actions"));
    config.rotation_actions = std::uint32_t(flags.integer("rotation-actions"));
    config.seed = std::uint64_t(flags.integer("seed"));
    config.trace_cut = float(flags.real("trace-cut"));
    config.keep_q_tables = flags.toggle("q-tables");
    if (flags.given("checkpoint")) config.checkpoint_path = flags.text("checkpoint");
    config.checkpoint_every = std::uint32_t(flags.integer("checkpoint-every"));
    if (flags.given("resume")) config.resume_from = flags.text("resume");
    config.validate();   // before the reference is read and a device is opened

    // The results folder is checked and staged before any work, and swapped in whole after it.
    check_ql_paths(flags, config);
    std::optional<outputs::ResultsFolder> folder;
    if (flags.given("out")) folder.emplace("ql", outputs::NamedPath{"--out", flags.text("out")});
    std::string source;
    const motion::Reference reference = reference_from(flags, source);
    std::unique_ptr<Backend> backend = backend_from(flags);
    std::cout.flush();   // the progress goes to stderr: keep the two in order on a shared terminal or pipe
    const ql::Result result = ql::run(*backend, reference, config,
                                      [&](std::uint32_t done) { show_progress(done, config.iterations); });

    std::cout << "reference " << source << ": " << reference.frames << " frames x " << reference.transforms()
              << " transformations\n"
              << backend->name() << " " << backend->device_description() << "\n"
              << std::fixed << std::setprecision(3) << config.characters << " characters x " << config.iterations
              << " iterations x " << config.steps << " steps: " << result.learn_seconds * 1e3 << " ms, "
              << result.learn_seconds * 1e3 / config.characters << " ms per character, " << std::setprecision(1);
    // A run resumed from its last checkpoint learns nothing more.
    if (result.q_updates > 0) std::cout << double(result.q_updates) / result.learn_seconds / 1e6 << " M Q-updates/s\n";
    else std::cout << "nothing left to learn after the checkpoint\n";
    // The tables stay in the backend for the run (QlSession): only the problem, the results and checkpoints cross.
    std::cout << "host <-> backend: " << result.traffic.uploaded_bytes << " bytes up, " << result.traffic.downloaded_bytes
              << " bytes down (Q table reads: " << result.traffic.q_table_reads << ")\n";
    std::cout << std::setprecision(3) << "error (mean |learned - original|): iteration 1 " << result.error_mean.front()
              << ", iteration " << config.iterations << " mean " << result.error_mean.back() << " min "
              << result.error_min.back() << " max " << result.error_max.back() << "; best character "
              << result.best_character << "\n";

    if (folder) {
        write_error_curves(folder->file("errors.csv"), result);
        motion::write_reference_csv_file(folder->file("greedy_motion.csv"), result.motion(reference, result.best_character));
        if (config.keep_q_tables) write_q_tables(folder->file("q_tables.csv"), result);
        folder->commit();
        const std::filesystem::path out = flags.text("out");
        if (folder->discards()) {
            std::cout << "discarded the results (--out is a device)\n";
        } else {
            std::cout << "wrote " << (out / "errors.csv").string() << ", " << (out / "greedy_motion.csv").string()
                      << (config.keep_q_tables ? ", " + (out / "q_tables.csv").string() : "") << "\n";
        }
    }
    return 0;
}

}  // namespace pe::cli
