// `popengine ga`: the paper's GA controller on a reference motion, every pairing x mating setting and trial in
// one batch; prints the paper's table layout and writes the full results as JSON.
#include <bit>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>

#include "../checkpoint_file.hpp"
#include "commands.hpp"
#include "common_flags.hpp"
#include "ga_output.hpp"
#include "output_paths.hpp"
#include "../errors.hpp"
#include "../ga/ga.hpp"
#include "../motion/bvh.hpp"
#include "../temporary_files.hpp"
#if POPENGINE_HAVE_MPI
#include "../mpi/mpi_exchange.hpp"
#endif

namespace pe::cli {
namespace {

std::vector<Flag> ga_flags() {
    using Kind = Flag::Kind;
    return {
        {"population", Kind::integer, "320", "chromosomes per population, N", 4, 1e8},
        {"keep", Kind::real, "0.5", "fraction kept by natural selection", 0, 1, {}, Flag::Ends::open},
        {"oversample", Kind::integer, "2", "the first population is the best N of this many x N", 1, 100},
        {"pairing", Kind::text, "random", "top-bottom, random, rank-weighted, cost-weighted, tournament; a comma list or all"},
        {"mating", Kind::text, "blend", "crossover (two-point), uniform, blend; a comma list or all"},
        {"blend-rate", Kind::text, "per-gene", "b of the paper's Eq. 3 in [0, 1], or per-gene (drawn per gene)"},
        {"mutation-rate", Kind::real, "0.05", "fraction of offspring genes redrawn in [-m_t, m_t) (m_t: the channel's largest increment, or the benchmark's range)", 0, 1},
        {"tournament-size", Kind::integer, "2", "chromosomes drawn per tournament", 1, 1e6},
        {"ac", Kind::real, "1.5", "acceptable cost AC: a population stops below it (a benchmark's default: 0, never)", 0, 1e30},
        {"mi", Kind::integer, "100", "maximum generations MI", 1, 1e7},
        {"trials", Kind::integer, "1", "independent trials of every setting", 1, 1e6},
        {"layout", Kind::choice, "clustered", "clustered (a population per frame) or whole (one per motion)", 0, 0,
         {"clustered", "whole"}},
        {"chaining", Kind::choice, "original", "clustered: cluster f starts from the best pose learned through f - 1 "
         "(learned, the paper's; popengine learn's default) or from the original pose of frame f - 1 (original)", 0, 0,
         {"learned", "original"}},
        {"cost", Kind::choice, "mae", "mean absolute difference (the paper's Eq. 1) or rmse", 0, 0, {"mae", "rmse"}},
        {"seed", Kind::integer, "1", "seed of every random draw", 0, 9.2e18},
        {"islands", Kind::integer, "1", "islands per problem (setting, trial, cluster) that exchange migrants", 1, 1e5},
        {"topology", Kind::choice, "ring", "which islands send to which", 0, 0, {"ring", "full", "none"}},
        {"replacement", Kind::choice, "worst", "what arriving migrants replace", 0, 0, {"worst", "random"}},
        {"migration-period", Kind::integer, "10", "generations between migrations", 1, 1e7},
        {"migrants", Kind::integer, "1", "best chromosomes each island sends to each neighbour", 1, 1e7},
    };
}

// Only popengine ga has them: the main job (learn) runs its GA in one go.
std::vector<Flag> checkpoint_flags() {
    using Kind = Flag::Kind;
    return {
        {"checkpoint", Kind::text, "", "write the run's state to this file every --checkpoint-every generations and at the end"},
        {"checkpoint-every", Kind::integer, "10", "generations between checkpoints", 1, 1e7},
        {"resume", Kind::text, "", "continue the run a checkpoint holds (same flags; --mi may be larger)"},
    };
}

// The list's values, or an InputError naming the flag: the parsers' own messages do not know which flag it was.
template <typename Value, typename Parse>
std::vector<Value> parse_list(const Flags& flags, const std::string& flag, const std::vector<Value>& all, Parse parse) {
    const std::string& text = flags.text(flag);
    if (text == "all") return all;
    std::vector<Value> values;
    try {
        for (const std::string& name : split_list(text)) values.push_back(parse(name));
    } catch (const InputError& error) {
        throw InputError("popengine ga: --" + flag + ": " + error.what());
    }
    if (values.empty()) throw InputError("popengine ga: --" + flag + " lists no value");
    return values;
}

// Every path is checked before any work, so a typo costs no run and no output lands on an input or another
// output. `out`, `checkpoint` and `resume` are the names this process uses (per rank under --mpi).
void check_ga_paths(const Flags& flags, const std::string& out, const std::string& checkpoint, const std::string& resume) {
    std::vector<outputs::NamedPath> inputs = reference_inputs(flags);
    if (!resume.empty()) {
        if (const auto problem = pe::checkpoint::not_a_checkpoint_file(resume))
            throw InputError("popengine ga: --resume " + resume + ": " + *problem);
        // Resuming from the checkpoint being written continues it; any other checkpoint is an input to keep.
        if (checkpoint.empty() || outputs::resolved(resume) != outputs::resolved(checkpoint))
            inputs.push_back({"--resume", resume});
    }
    std::vector<outputs::OutputPath> files = {{{"--out", out}}};
    if (!checkpoint.empty()) files.push_back({{"--checkpoint", checkpoint}});
    outputs::check_paths("ga", inputs, files);
    for (const outputs::OutputPath& file : files) {
        outputs::check_output_file("ga", file.named);
        outputs::sweep_stale_temporaries(file.named.path);
    }
    if (!checkpoint.empty()) outputs::SignalCleanup::instance().add_checkpoint(checkpoint, flags.text("checkpoint"));
}

}  // namespace

ga::Config ga_config_from(const Flags& flags) {
    ga::Config config;
    config.population = std::uint32_t(flags.integer("population"));
    config.keep_fraction = flags.real("keep");
    config.oversample = std::uint32_t(flags.integer("oversample"));
    const auto pairings = parse_list<ga::Pairing>(
        flags, "pairing",
        {ga::Pairing::top_bottom, ga::Pairing::random, ga::Pairing::rank_weighted, ga::Pairing::cost_weighted,
         ga::Pairing::tournament},
        ga::parse_pairing);
    const auto matings = parse_list<ga::Mating>(
        flags, "mating", {ga::Mating::two_point, ga::Mating::uniform, ga::Mating::blend}, ga::parse_mating);
    config.settings.clear();
    for (ga::Pairing pairing : pairings)
        for (ga::Mating mating : matings) config.settings.push_back({pairing, mating});
    const std::string& blend = flags.text("blend-rate");
    if (blend != "per-gene") {
        const std::optional<float> b = motion::parse_float(blend);
        if (!b || *b < 0.0f || *b > 1.0f) {
            throw InputError("popengine ga: --blend-rate must be per-gene or a number in [0, 1], got '" + blend + "'");
        }
        config.blend_rate = *b;
    }
    config.mutation_rate = flags.real("mutation-rate");
    config.tournament_size = std::uint32_t(flags.integer("tournament-size"));
    config.acceptable_cost = flags.real("ac");
    config.max_generations = std::uint32_t(flags.integer("mi"));
    config.trials = std::uint32_t(flags.integer("trials"));
    config.layout = ga::parse_layout(flags.text("layout"));
    config.chaining = ga::parse_chaining(flags.text("chaining"));
    config.cost = parse_cost_kind(flags.text("cost"));
    config.seed = std::uint64_t(flags.integer("seed"));
    // The limits that join two flags, which the table's per-flag ranges cannot say; validate() checks them again
    // for library callers, in the config's words.
    if (!(config.keep_fraction > 0.0 && config.keep_fraction < 1.0) || config.kept() < 2 || config.kept() >= config.population) {
        throw InputError("popengine ga: --keep " + flags.text("keep") + " keeps " + std::to_string(config.kept()) + " of --population " +
                         std::to_string(config.population) + " chromosomes; at least 2 parents and 1 child are needed");
    }
    config.islands.islands = std::uint32_t(flags.integer("islands"));
    config.islands.topology = ga::parse_topology(flags.text("topology"));
    config.islands.replacement = ga::parse_replacement(flags.text("replacement"));
    config.islands.period = std::uint32_t(flags.integer("migration-period"));
    config.islands.migrants = std::uint32_t(flags.integer("migrants"));
    if (config.tournament_size > config.kept()) {
        throw InputError("popengine ga: --tournament-size " + flags.text("tournament-size") + " exceeds the " +
                         std::to_string(config.kept()) + " chromosomes kept");
    }
    config.validate();
    return config;
}

std::vector<Flag> ga_config_flags() { return ga_flags(); }

std::vector<Flag> problem_flags() {
    using Kind = Flag::Kind;
    return {
        {"problem", Kind::choice, "walk", "what to optimise: the walk on the reference, or a benchmark", 0, 0,
         {"walk", "sphere", "rastrigin", "rosenbrock", "ackley"}},
        {"genes", Kind::integer, "30", "a benchmark's genes per chromosome, G (the walk's come from the reference)", 1, 1e6},
    };
}

void use_problem_defaults(const Flags& flags, const std::optional<ga::Problem>& problem, ga::Config& config) {
    if (problem && !flags.given("ac")) config.acceptable_cost = 0.0;
}

std::optional<ga::Problem> problem_from(const Flags& flags) {
    const std::string& name = flags.text("problem");
    if (name == "walk") {
        if (flags.given("genes")) throw InputError("popengine ga: --genes is for a benchmark; the walk's come from the reference");
        return std::nullopt;
    }
    for (const char* walk_only : {"layout", "chaining", "cost", "bvh", "reference-csv", "cycle-start", "cycle-end", "channels", "frames"}) {
        if (flags.given(walk_only)) {
            throw InputError("popengine ga: --" + std::string(walk_only) + " is the walk's, not --problem " + name + "'s");
        }
    }
    return ga::benchmark_problem(name, std::uint32_t(flags.integer("genes")));
}

int run_ga(int argc, char** argv) {
    Flags flags("ga", "The paper's GA controller: learns the reference's transformations; every setting and trial in one batch.",
                join_flags(ga_flags(), problem_flags(), checkpoint_flags(), reference_flags(), backend_flags(),
                           std::vector<Flag>{{"out", Flag::Kind::text, "ga.json",
                                              "results as JSON (written to a temporary name, then renamed; a character "
                                              "device or FIFO, such as /dev/null to discard them, is written through); "
                                              "under --mpi each rank writes NAME.rankR.json"},
                                             {"mpi", Flag::Kind::toggle, "",
                                              "islands spread over the ranks of an MPI job (mpirun -np R popengine ga ...)"},
                                             {"profile", Flag::Kind::toggle, "",
                                              "after the table, each backend op's calls and time (also in the JSON's op_seconds)"}}));
    flags.parse(argc, argv, 2);
    if (flags.help_requested()) {
        std::cout << flags.help();
        return 0;
    }
    ga::Config config = ga_config_from(flags);
    std::unique_ptr<ga::MigrantExchange> exchange;
    std::string out = flags.text("out");
    std::string checkpoint = flags.given("checkpoint") ? flags.text("checkpoint") : "";
    std::string resume = flags.given("resume") ? flags.text("resume") : "";
    if (flags.toggle("mpi")) {
#if POPENGINE_HAVE_MPI
        exchange = std::make_unique<mpi::MpiExchange>();
        config.exchange = exchange.get();
        const std::string rank = ".rank" + std::to_string(exchange->rank());
        const std::filesystem::path path = out;
        // A device or FIFO (/dev/null) takes every rank's output as it is.
        if (!is_written_through(out)) out = (path.parent_path() / (path.stem().string() + rank + path.extension().string())).string();
        // A checkpoint holds its rank's islands (its fingerprint names the rank): each rank writes and resumes F.rankR.
        if (!checkpoint.empty() && !is_written_through(checkpoint)) checkpoint += rank;
        if (!resume.empty()) resume += rank;
#else
        throw InputError("popengine ga: --mpi: this popengine was built without MPI (scripts/install-mpi-deps.sh, then rebuild)");
#endif
    }
    check_ga_paths(flags, out, checkpoint, resume);
    config.checkpoint_path = checkpoint;
    config.checkpoint_every = std::uint32_t(flags.integer("checkpoint-every"));
    config.resume_from = resume;
    config.validate();
    const std::optional<ga::Problem> problem = problem_from(flags);
    const std::optional<LoadedReference> loaded =
        problem ? std::nullopt : std::optional<LoadedReference>(load_reference(flags));
    const GaSubject subject = problem ? GaSubject{"", Json(), &ga::benchmark(flags.text("problem"))}
                                      : GaSubject{loaded->source, cycle_json(*loaded), nullptr};
    use_problem_defaults(flags, problem, config);
    auto backend = backend_from(flags);
    // A failure mid-run (a lost device) keeps what was computed in the last checkpoint: say how to continue when
    // this run wrote it or resumed from it. main reports the error itself.
    auto checkpoint_time = [&] {
        std::error_code missing;
        return std::filesystem::last_write_time(config.checkpoint_path, missing);
    };
    const auto checkpoint_before = checkpoint_time();
    const ga::Result result = [&] {
        try {
            return problem ? ga::run(*backend, *problem, config) : ga::run(*backend, loaded->reference, config);
        } catch (const InputError&) {
            throw;
        } catch (const std::exception&) {
            const bool ours = checkpoint_time() != checkpoint_before || config.resume_from == config.checkpoint_path;
            if (!config.checkpoint_path.empty() && std::filesystem::exists(config.checkpoint_path) && ours) {
                std::cerr << "popengine ga: the run stopped; " << config.checkpoint_path
                          << " holds its last checkpoint: continue with the same flags and --resume "
                          << flags.text("checkpoint") << "\n";
            }
            throw;
        }
    }();
    // One run per backend, so its cumulative op times are this run's.
    const OpTimes op_times = backend->op_times();
    if (!exchange || exchange->rank() == 0) {
        print_ga_table(std::cout, config, result, backend->device_description(), subject);
        if (flags.toggle("profile")) print_op_profile(std::cout, op_times, result.seconds);
    }
    write_ga_json(out, config, result, subject, backend->device_description(), op_times);
    if (exchange) {
        // A fingerprint of every population's best-cost curve, bit for bit: equal runs print equal digests.
        std::uint64_t digest = 14695981039346656037ull;
        for (const ga::PopulationResult& population : result.populations) {
            for (float cost : population.best_cost_curve) {
                digest = (digest ^ std::bit_cast<std::uint32_t>(cost)) * 1099511628211ull;
            }
        }
        std::cout << "rank " << exchange->rank() << " digest " << std::hex << digest << std::dec << "\n";
        std::cout << "rank " << exchange->rank() << " of " << exchange->ranks() << ": " << result.migrants_moved
                  << " migrants moved within the rank, " << result.migrants_sent << " sent, " << result.migrants_received
                  << " received; wrote " << out << "\n";
    } else {
        std::cout << "wrote " << out << "\n";
    }
    return 0;
}

}  // namespace pe::cli
