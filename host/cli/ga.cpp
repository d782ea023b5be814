// `popengine ga`: the paper's GA controller on a reference motion, every pairing x mating setting and trial in
// one batch; prints the paper's table layout and writes the full results as JSON.
#include <iomanip>
#include <iostream>

#include "cli/commands.hpp"
#include "cli/common_flags.hpp"
#include "cli/ga_output.hpp"
#include "errors.hpp"
#include "ga/ga.hpp"
#include "motion/bvh.hpp"

namespace pe::cli {
namespace {

std::vector<Flag> ga_flags() {
    using Kind = Flag::Kind;
    return {
        {"population", Kind::integer, "320", "chromosomes per population, N", 4, 1e8},
        {"keep", Kind::real, "0.5", "fraction kept by natural selection", 0, 1},
        {"oversample", Kind::integer, "2", "the first population is the best N of this many x N", 1, 100},
        {"pairing", Kind::text, "random", "top-bottom, random, rank-weighted, cost-weighted, tournament; a comma list or all"},
        {"mating", Kind::text, "blend", "crossover (two-point), uniform, blend; a comma list or all"},
        {"blend-rate", Kind::text, "per-gene", "b of the paper's Eq. 3 in [0, 1], or per-gene (drawn per gene)"},
        {"mutation-rate", Kind::real, "0.05", "fraction of offspring genes redrawn in [-m, m]", 0, 1},
        {"tournament-size", Kind::integer, "2", "chromosomes drawn per tournament", 1, 1e6},
        {"ac", Kind::real, "1.5", "acceptable cost AC: a population stops below it", 0, 1e30},
        {"mi", Kind::integer, "100", "maximum generations MI", 1, 1e7},
        {"trials", Kind::integer, "1", "independent trials of every setting", 1, 1e6},
        {"layout", Kind::choice, "clustered", "clustered (a population per frame) or whole (one per motion)", 0, 0,
         {"clustered", "whole"}},
        {"cost", Kind::choice, "mae", "mean absolute difference (the paper's Eq. 1) or rmse", 0, 0, {"mae", "rmse"}},
        {"seed", Kind::integer, "1", "seed of every random draw", 0, 9.2e18},
    };
}

template <typename Value, typename Parse>
std::vector<Value> parse_list(const std::string& text, const std::vector<Value>& all, Parse parse) {
    if (text == "all") return all;
    std::vector<Value> values;
    for (const std::string& name : split_list(text)) values.push_back(parse(name));
    if (values.empty()) throw InputError("an empty list was given");
    return values;
}

}  // namespace

ga::Config ga_config_from(const Flags& flags) {
    ga::Config config;
    config.population = std::uint32_t(flags.integer("population"));
    config.keep_fraction = flags.real("keep");
    config.oversample = std::uint32_t(flags.integer("oversample"));
    const auto pairings = parse_list<ga::Pairing>(
        flags.text("pairing"),
        {ga::Pairing::top_bottom, ga::Pairing::random, ga::Pairing::rank_weighted, ga::Pairing::cost_weighted,
         ga::Pairing::tournament},
        ga::parse_pairing);
    const auto matings = parse_list<ga::Mating>(
        flags.text("mating"), {ga::Mating::two_point, ga::Mating::uniform, ga::Mating::blend}, ga::parse_mating);
    config.settings.clear();
    for (ga::Pairing pairing : pairings)
        for (ga::Mating mating : matings) config.settings.push_back({pairing, mating});
    const std::string& blend = flags.text("blend-rate");
    if (blend != "per-gene") {
        const std::optional<float> b = motion::parse_float(blend);
        if (!b || *b < 0.0f || *b > 1.0f) throw InputError("--blend-rate must be per-gene or a number in [0, 1], got '" + blend + "'");
        config.blend_rate = *b;
    }
    config.mutation_rate = flags.real("mutation-rate");
    config.tournament_size = std::uint32_t(flags.integer("tournament-size"));
    config.acceptable_cost = flags.real("ac");
    config.max_generations = std::uint32_t(flags.integer("mi"));
    config.trials = std::uint32_t(flags.integer("trials"));
    config.layout = ga::parse_layout(flags.text("layout"));
    config.cost = parse_cost_kind(flags.text("cost"));
    config.seed = std::uint64_t(flags.integer("seed"));
    config.validate();
    return config;
}

std::vector<Flag> ga_config_flags() { return ga_flags(); }

int run_ga(int argc, char** argv) {
    Flags flags("ga", "The paper's GA controller: learns the reference's transformations; every setting and trial in one batch.",
                join_flags(ga_flags(), reference_flags(), backend_flags(),
                           std::vector<Flag>{{"out", Flag::Kind::text, "ga.json",
                                              "results as JSON (written to a temporary name, then renamed)"}}));
    flags.parse(argc, argv, 2);
    if (flags.help_requested()) {
        std::cout << flags.help();
        return 0;
    }
    const ga::Config config = ga_config_from(flags);
    const LoadedReference loaded = load_reference(flags);
    auto backend = backend_from(flags);
    const ga::Result result = ga::run(*backend, loaded.reference, config);
    print_ga_table(std::cout, config, result, backend->device_description());
    write_ga_json(flags.text("out"), config, result, loaded.source, backend->device_description());
    std::cout << "wrote " << flags.text("out") << "\n";
    return 0;
}

}  // namespace pe::cli
