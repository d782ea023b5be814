// popengine learn's plan (cli/learn.hpp): its flags, and the configs of both controllers read from them.
#include <string>

#include "ga_output.hpp"
#include "learn.hpp"
#include "../errors.hpp"

namespace pe::cli {
namespace {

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

}  // namespace

// popengine ga's flags, but the main job chains on the learned pose: the one that does not drift.
std::vector<Flag> learn_ga_flags() {
    using namespace std::string_literals;   // strings moved in: a literal assigned trips GCC 12's false -Wrestrict
    std::vector<Flag> flags = ga_config_flags();
    for (Flag& flag : flags) {
        if (flag.name == "chaining") flag.default_value = "learned"s;
        // AC sums file units and degrees, so no one value means "fits" on every rig: learn runs to MI, whose clips
        // keep their stance feet planted; the paper's 1.5 stays where its experiments are reproduced (bench/).
        if (flag.name == "ac") {
            flag.default_value = "0"s;
            flag.help = "acceptable cost AC: a population stops below it (learn: 0, every population runs MI "
                        "generations; the paper's 1.5 is in mixed units)";
        }
    }
    return flags;
}

std::vector<Flag> learn_command_flags() {
    return join_flags(learn_flags(), learn_ga_flags(), reference_flags(), backend_flags());
}

LearnPlan plan_learn(const Flags& flags) {
    LearnPlan plan{std::uint32_t(flags.integer("runs")), ga_config_from(flags), {}};
    check_ga_flags(flags, plan.ga);
    plan.ga.trials = plan.runs;
    plan.ga.follow_motion_error = true;
    plan.ql.characters = plan.runs;
    plan.ql.iterations = std::uint32_t(flags.integer("ql-iterations"));
    plan.ql.steps = std::uint32_t(flags.integer("ql-steps"));
    plan.ql.seed = plan.ga.seed;
    plan.ql.validate();
    return plan;
}

}  // namespace pe::cli
