// The Q-learning controller's throughput on both backends in one run, and the paper's 20 vs 40 steps finding.
// Throughput: the paper's run (20 iterations x 40 steps) for B characters on the bundled CMU walk; the time is
// the learning alone (Result::learn_seconds: the threaded loop, or the one submit with its wait), after a warm-up
// run that builds the pipeline and compiles the shader. Counters: Q updates/s (one per frame of an episode),
// characters/s, ms per character.
// Error: B = 1000 characters, the mean (min, max) Figure 8 error after iteration 1 and after the last.
#include <benchmark/benchmark.h>

#include <iostream>
#include <memory>

#include "backend.hpp"
#include "motion/bundled.hpp"
#include "motion/reference.hpp"
#include "ql/ql.hpp"

namespace {

const pe::motion::Reference& bundled_reference() {
    static const pe::motion::Reference reference = pe::motion::extract_reference(pe::motion::bundled_walk());
    return reference;
}

void bench_throughput(benchmark::State& state, pe::Backend* backend, std::uint32_t characters) {
    pe::ql::Config config;
    config.characters = characters;
    double seconds = 0;
    std::uint64_t updates = 0;
    for (auto _ : state) {
        const pe::ql::Result result = pe::ql::run(*backend, bundled_reference(), config);
        state.SetIterationTime(result.learn_seconds);
        seconds += result.learn_seconds;
        updates += result.q_updates;
    }
    state.counters["Q_updates/s"] = double(updates) / seconds;
    state.counters["characters/s"] = double(characters) * state.iterations() / seconds;
    state.counters["ms/character"] = seconds * 1e3 / (double(characters) * state.iterations());
}

void bench_error(benchmark::State& state, pe::Backend* backend, bool synthetic, std::uint32_t steps) {
    pe::ql::Config config;
    config.characters = 1000;
    config.steps = steps;
    const pe::motion::Reference reference = synthetic ? pe::ql::synthetic_walk(25) : bundled_reference();
    for (auto _ : state) {
        const pe::ql::Result result = pe::ql::run(*backend, reference, config);
        state.SetIterationTime(result.learn_seconds);
        state.counters["error_iteration_1"] = result.error_mean.front();
        state.counters["error_last_mean"] = result.error_mean.back();
        state.counters["error_last_min"] = result.error_min.back();
        state.counters["error_last_max"] = result.error_max.back();
    }
}

}  // namespace

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    std::vector<std::unique_ptr<pe::Backend>> backends;
    backends.push_back(pe::make_cpu_backend(0));
    try {
        backends.push_back(pe::make_vulkan_backend(std::nullopt));
    } catch (const std::exception& error) {
        std::cerr << "popengine_ql_bench: Vulkan backend unavailable (" << error.what() << "); CPU only\n";
    }
    for (auto& backend : backends) {
        benchmark::AddCustomContext("backend." + backend->name(), backend->device_description());
        pe::ql::Config warm_up;
        pe::ql::run(*backend, bundled_reference(), warm_up);
        for (std::uint32_t characters : {1u, 100u, 10000u}) {
            const std::string name = "ql/" + backend->name() + "/B" + std::to_string(characters);
            benchmark::RegisterBenchmark(name.c_str(), bench_throughput, backend.get(), characters)
                ->Unit(benchmark::kMillisecond)
                ->UseManualTime()
                ->Iterations(1)
                ->Repetitions(characters < 10000 ? 3 : 1)
                ->ReportAggregatesOnly(characters < 10000);
        }
    }
    for (bool synthetic : {false, true}) {
        for (std::uint32_t steps : {20u, 40u}) {
            const std::string name = std::string("ql_error/cpu/") + (synthetic ? "synthetic" : "cmu_07_01") +
                                     "/B1000/steps" + std::to_string(steps);
            benchmark::RegisterBenchmark(name.c_str(), bench_error, backends.front().get(), synthetic, steps)
                ->Unit(benchmark::kMillisecond)
                ->UseManualTime()
                ->Iterations(1);
        }
    }
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
