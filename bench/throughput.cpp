// popengine_throughput: the GA's generation loop on the CPU and Vulkan backends beside the plain one-thread C++
// loop of bench/peers.cpp and a STREAM-like triad, all in one process so that every ratio comes from the same
// machine state. Whole motion (G = 150) at N = 320, 10^4, 10^5, 10^6, and the paper's clustered layout (25
// populations of N = 320, G = 6); the paper's single N = 320 x 100-generation run end to end. Prints markdown.
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <thread>

#include "backend.hpp"
#include "errors.hpp"
#include "ga/ga.hpp"
#include "motion/bundled.hpp"
#include "measure.hpp"
#include "peers.hpp"
#include "stream.hpp"

namespace pe::bench {
namespace {

using Clock = std::chrono::steady_clock;

std::string mega(double rate) { return fixed(rate / 1e6, 2) + " M"; }

// One engine at one size: evaluations/s of the generation loop and of the whole process, and the cores it kept busy.
struct Measure {
    double loop_rate = 0;
    double run_rate = 0;
    double cores = 0;
    double run_ms = 0;
};

Measure time_popengine(Backend& backend, const motion::Reference& reference, const ga::Config& config) {
    const GaTiming timing = time_ga_run(backend, reference, config);
    return {timing.loop_rate, timing.run_rate, timing.cores, timing.run_seconds * 1e3};
}

Measure time_plain_loop(const WholeMotionCost& cost, std::uint32_t population, std::uint32_t generations, std::uint32_t seed) {
    const double cpu_before = process_cpu_seconds();
    const auto started = Clock::now();
    const PeerRun run = plain_ga_loop(cost, population, generations, 0.05, seed);
    const double wall = std::chrono::duration<double>(Clock::now() - started).count();
    Measure m;
    m.loop_rate = run.evaluations_per_second();
    m.run_rate = double(run.evaluations + population) / wall;
    m.cores = (process_cpu_seconds() - cpu_before) / wall;
    m.run_ms = wall * 1e3;
    return m;
}

Measure median_of(int repeats, const std::function<Measure()>& once) {
    std::vector<Measure> runs;
    for (int r = 0; r < repeats; ++r) runs.push_back(once());
    auto pick = [&](double Measure::*field) {
        std::vector<double> values;
        for (const Measure& m : runs) values.push_back(m.*field);
        return median(values);
    };
    return {pick(&Measure::loop_rate), pick(&Measure::run_rate), pick(&Measure::cores), pick(&Measure::run_ms)};
}

int run(int repeats, bool quick) {
    const motion::Reference reference = motion::extract_reference(motion::bundled_walk());
    const WholeMotionCost cost(reference);
    std::vector<std::unique_ptr<Backend>> backends;
    backends.push_back(make_cpu_backend(0));
    std::string vulkan_device = "unavailable";
    try {
        backends.push_back(make_vulkan_backend(std::nullopt));
        vulkan_device = backends.back()->device_description();
    } catch (const std::exception& error) {
        vulkan_device = std::string("unavailable: ") + error.what();
    }
    const Bandwidth bandwidth = measure_bandwidth(std::size_t(1) << 29, std::thread::hardware_concurrency(), repeats);
    const double bytes_per_evaluation = 3.0 * cost.genes() * 4;   // two parents read, the child written
    const double roofline = bandwidth.triad_bytes_per_second / bytes_per_evaluation;

    std::cout << "# popengine throughput\n\nMachine: " << cpu_model() << ", " << std::thread::hardware_concurrency()
              << " hardware threads; CPU backend: " << backends[0]->device_description() << "; Vulkan: " << vulkan_device
              << ". " << utc_now() << ". Medians of " << repeats << " runs.\n"
              << "STREAM-like triad, " << std::thread::hardware_concurrency() << " threads: "
              << fixed(bandwidth.triad_bytes_per_second / 1e9, 1) << " GB/s, so a child that reads two parents and "
              << "writes itself (3 x 150 x 4 bytes) is bounded at " << mega(roofline) << " evaluations/s.\n\n"
              << "| layout | N | engine | loop evaluations/s | process evaluations/s | cores used | x plain loop | of roofline |\n"
              << "|---|---|---|---|---|---|---|---|\n";
    const std::vector<std::uint32_t> sizes = quick ? std::vector<std::uint32_t>{320, 10000}
                                                   : std::vector<std::uint32_t>{320, 10000, 100000, 1000000};
    for (const std::uint32_t n : sizes) {
        const auto generations = std::uint32_t(std::clamp(4e6 / n, 3.0, 1000.0));
        const Measure plain = median_of(repeats, [&] { return time_plain_loop(cost, n, generations, 1); });
        auto row = [&](const std::string& engine, const Measure& m) {
            std::cout << "| whole | " << n << " | " << engine << " | " << mega(m.loop_rate) << " | " << mega(m.run_rate)
                      << " | " << fixed(m.cores, 2) << " | " << fixed(m.loop_rate / plain.loop_rate, 2) << "x | "
                      << fixed(100.0 * m.loop_rate / roofline, 1) << "% |\n" << std::flush;
        };
        for (auto& backend : backends) {
            const auto backend_generations = backend->name() == "cpu" ? generations : std::max(3u, generations / 4);
            try {
                row("popengine " + backend->name(), median_of(repeats, [&] {
                        return time_popengine(*backend, reference, throughput_config(n, backend_generations));
                    }));
            } catch (const ResourceError& refused) {
                std::cout << "| whole | " << n << " | popengine " << backend->name() << " | refused: " << refused.what()
                          << " | | | | |\n";
            }
        }
        row("plain C++ loop (1 thread)", plain);
    }
    std::cout << "\n| the paper's clustered layout: 25 populations x N = 320, G = 6 | loop evaluations/s | cores used |\n|---|---|---|\n";
    // Vulkan in one submission a generation (lavapipe's default) and in two halves, the host pairing and ranking
    // one while the device breeds the other (a GPU's).
    std::vector<std::pair<std::string, Backend*>> clustered{{"popengine cpu", backends[0].get()}};
    std::vector<std::unique_ptr<Backend>> vulkan_choices;
    if (backends.size() > 1) {
        for (const char* overlap : {"0", "1"}) {
            setenv("POPENGINE_VULKAN_OVERLAP", overlap, 1);
            vulkan_choices.push_back(make_vulkan_backend(std::nullopt));
            unsetenv("POPENGINE_VULKAN_OVERLAP");
        }
        clustered.push_back({"popengine vulkan, one submission a generation", vulkan_choices[0].get()});
        clustered.push_back({"popengine vulkan, two halves overlapping host and device", vulkan_choices[1].get()});
    }
    for (auto& [engine, backend] : clustered) {
        ga::Config config = throughput_config(320, 200);
        config.layout = ga::Layout::clustered;
        const Measure m = median_of(repeats, [&] { return time_popengine(*backend, reference, config); });
        std::cout << "| " << engine << " | " << mega(m.loop_rate) << " | " << fixed(m.cores, 2) << " |\n";
    }
    std::cout << "\n| the paper's single run, N = 320 x 100 generations, end to end | ms |\n|---|---|\n";
    for (auto& backend : backends) {
        for (const ga::Layout layout : {ga::Layout::whole_motion, ga::Layout::clustered}) {
            ga::Config config = throughput_config(320, 100);
            config.layout = layout;
            ga::run(*backend, reference, config);   // warm: pipelines built
            const Measure m = median_of(std::max(repeats, 5), [&] { return time_popengine(*backend, reference, config); });
            std::cout << "| popengine " << backend->name() << ", " << ga::to_string(layout) << " | " << fixed(m.run_ms, 1) << " |\n";
        }
    }
    const Measure plain = median_of(std::max(repeats, 5), [&] { return time_plain_loop(cost, 320, 100, 1); });
    std::cout << "| plain C++ loop, whole | " << fixed(plain.run_ms, 1) << " |\n";
    return 0;
}

}  // namespace
}  // namespace pe::bench

int main(int argc, char** argv) {
    int repeats = 3;
    bool quick = false;
    for (int i = 1; i < argc; ++i) {
        const std::string flag = argv[i];
        if (flag == "--quick") quick = true;
        else if (flag == "--repeats" && i + 1 < argc) repeats = std::max(1, std::atoi(argv[++i]));
        else {
            std::cerr << "usage: popengine_throughput [--repeats K] [--quick]\n";
            return 2;
        }
    }
    try {
        return pe::bench::run(repeats, quick);
    } catch (const std::exception& error) {
        std::cerr << "popengine_throughput: " << error.what() << "\n";
        return 1;
    }
}
