// How GA results are shown and stored: the paper's table layout on a terminal, everything in JSON.
#pragma once
#include <ostream>
#include <optional>
#include <string>

#include "../backend.hpp"
#include "flags.hpp"
#include "json.hpp"
#include "../ga/ga.hpp"
#include "../ga/problem.hpp"

namespace pe::cli {

// The ga command's flags, also used by the main job; the config they describe (validated).
std::vector<Flag> ga_config_flags();
ga::Config ga_config_from(const Flags& flags);
// --problem and --genes (popengine ga's), and the benchmark they name; none for the walk. InputError for a
// walk-only flag (--layout, --cost, a reference) given with a benchmark.
std::vector<Flag> problem_flags();
std::optional<ga::Problem> problem_from(const Flags& flags);
// A benchmark's cost only approaches its minimum 0, so unless --ac is given it runs every generation (AC 0).
void use_problem_defaults(const Flags& flags, const std::optional<ga::Problem>& problem, ga::Config& config);

// What a run optimised, as the outputs name it: the walk's reference and gait cycle (cycle_json in
// cli/common_flags.hpp), or a benchmark, whose trials' best chromosomes and distance to the optimum are shown.
struct GaSubject {
    std::string reference_source;
    Json cycle;
    const ga::Benchmark* benchmark = nullptr;
};

void print_ga_table(std::ostream& out, const ga::Config& config, const ga::Result& result, const std::string& device,
                    const GaSubject& subject);
// `op_times`: the run's backend op times, written as "op_seconds" (op_seconds_json).
void write_ga_json(const std::string& path, const ga::Config& config, const ga::Result& result,
                   const GaSubject& subject, const std::string& device, const OpTimes& op_times);

// The ops that ran (calls > 0), each with its calls, seconds on the backend's clock and host seconds inside
// the calls; "clock" names the clock, and "rest_seconds" is the run's seconds less every op's host seconds:
// the host's own share (set-up, ranking, pairing), measured as that difference, not by a timer of its own.
Json op_seconds_json(const OpTimes& op_times, double run_seconds);
// --profile: op, calls, total ms, ms per call, host ms and share of the run, then the rest, as in
// op_seconds_json.
void print_op_profile(std::ostream& out, const OpTimes& op_times, double run_seconds);

}  // namespace pe::cli
