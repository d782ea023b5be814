// What the whole-run benchmarks (popengine_experiments, popengine_throughput) measure and how they print it.
#pragma once
#include <string>
#include <vector>

#include "backend.hpp"
#include "ga/ga.hpp"
#include "motion/reference.hpp"

namespace pe::bench {

double median(std::vector<double> values);
std::string fixed(double value, int digits);
std::string si(double value);        // 12345678 -> "12.3 M"
std::string cpu_model();             // lscpu's model name, from /proc/cpuinfo
std::string utc_now();               // 2026-12-16T03:00:00Z
double process_cpu_seconds();        // user + system time of this process so far

// One ga::run: `loop_rate` counts the generation loop alone (children bred and costed per second, from the end of
// the initial population to the last generation), `run_rate` the whole run (initial candidates, set-up and
// allocation included); `cores` the process's CPU time over the run's wall time.
struct GaTiming {
    double loop_rate = 0;
    double run_rate = 0;
    double cores = 0;
    double run_seconds = 0;
};
GaTiming time_ga_run(Backend& backend, const motion::Reference& reference, const ga::Config& config);

// The throughput configuration: one whole-motion population (G = 150 on the bundled walk) that never stops early.
ga::Config throughput_config(std::uint32_t population, std::uint32_t generations);

}  // namespace pe::bench
