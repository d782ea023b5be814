// popengine learn in pieces, strung together by run_learn (learn.cpp): the plan read from the flags, the run of
// both controllers with their best runs' loops closed, and the report (learn_report.cpp): the results folder's
// files, summary.json and the printed table.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "../backend.hpp"
#include "common_flags.hpp"
#include "json.hpp"
#include "learn_outcome.hpp"
#include "output_paths.hpp"
#include "../ga/ga.hpp"
#include "../motion/loop.hpp"
#include "../ql/ql.hpp"

namespace pe::cli {

// What the flags ask for: one GA setting with --runs trials and QL with as many characters.
struct LearnPlan {
    std::uint32_t runs = 0;
    ga::Config ga;
    ql::Config ql;
};
// Throws InputError for flags learn refuses (learn_plan.cpp).
LearnPlan plan_learn(const Flags& flags);

// Both controllers' results, and each one's best run with its loop closed (motion/loop.hpp says how and why):
// what is written. Made in place and never moved, since `closed` and `ga_learned` refer into it.
struct LearnRun {
    LearnRun(const LearnPlan& plan, const LoadedReference& loaded, ga::Result ga_run, ql::Result ql_run);
    LearnRun(const LearnRun&) = delete;
    LearnRun& operator=(const LearnRun&) = delete;

    const LearnPlan& plan;
    const LoadedReference& loaded;
    const ga::Result ga_result;
    const ql::Result ql_result;
    const motion::LoopTarget loop;
    const Closed closed;
    const Outcome ga, ql;
    const EqualBudget equal;
    const motion::Reference& ga_learned;   // the best runs as learnt
    const motion::Reference ql_learned;
    const motion::Reference ga_motion, ql_motion;   // the same, loops closed
};

// The learned values, the Figure 8 files and, from a BVH, the clips and pictures into `folder`; returns the
// names written.
std::vector<std::string> write_learned_files(const outputs::ResultsFolder& folder, const LearnRun& run);

// summary.json's content; `written`: the files it lists.
Json learn_summary(const LearnRun& run, const Backend& backend, const std::vector<std::string>& written);

// The table and the closing lines; `out`: --out as given.
void print_learn_report(const LearnRun& run, const Backend& backend, const outputs::ResultsFolder& folder,
                        const std::string& out, const std::vector<std::string>& written);

}  // namespace pe::cli
