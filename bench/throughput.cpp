// popengine_throughput: the GA's generation loop on the CPU and Vulkan backends beside its peers (the fast plain
// one-thread C++ loop of bench/peers.cpp, the yardstick; the naive mt19937 loop; NumPy, and PyTorch where it is
// installed, through bench/array_peer.py) and a STREAM-like triad, all in one process, runs interleaved, so that
// every ratio comes from the same machine state. Whole motion (G = 150) at N = 10^4, 10^5, 10^6; the whole process
// at N = 10^5 x 100 generations; the paper's clustered layout (25 populations x N = 320 x G = 6) against the plain
// loop run on the same populations one after another; the paper's single N = 320 x 100-generation run. Prints
// the markdown of bench/results/throughput.md.
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <thread>

#include "backend.hpp"
#include "errors.hpp"
#include "ga/ga.hpp"
#include "measure.hpp"
#include "motion/bundled.hpp"
#include "peers.hpp"
#include "stream.hpp"

namespace pe::bench {
namespace {

using Clock = std::chrono::steady_clock;

std::string mega(double rate) { return fixed(rate / 1e6, 2) + " M"; }

// One engine's run: children/s of the generation loop, the whole process's wall time, the cores it kept busy.
struct Measure {
    double loop_rate = 0;
    double process_seconds = 0;
    double cores = 0;
    std::string refused;   // why it did not run, if it did not
};

template <typename Body>
Measure timed_process(Body body) {
    const double cpu_before = process_cpu_seconds();
    const auto started = Clock::now();
    Measure m;
    m.loop_rate = body();
    m.process_seconds = std::chrono::duration<double>(Clock::now() - started).count();
    m.cores = (process_cpu_seconds() - cpu_before) / m.process_seconds;
    return m;
}

Measure time_popengine(Backend& backend, const motion::Reference& reference, const ga::Config& config) {
    try {
        const GaTiming timing = time_ga_run(backend, reference, config);
        return {timing.loop_rate, timing.run_seconds, timing.cores, {}};
    } catch (const ResourceError& refused) {
        return {0, 0, 0, refused.what()};
    }
}

using Loop = PeerRun (*)(const WholeMotionCost&, std::uint32_t, std::uint32_t, double, std::uint32_t);

// The plain loop over `costs` one after another: one population, or the clustered layout's clusters.
Measure time_loop(Loop loop, const std::vector<WholeMotionCost>& costs, std::uint32_t population,
                  std::uint32_t generations) {
    return timed_process([&] {
        PeerRun total;
        for (const WholeMotionCost& cost : costs) {
            const PeerRun run = loop(cost, population, generations, 0.05, 1);
            total.evaluations += run.evaluations;
            total.seconds += run.seconds;
        }
        return total.evaluations_per_second();
    });
}

double children_cpu_seconds() {
    rusage usage{};
    getrusage(RUSAGE_CHILDREN, &usage);
    return double(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
           1e-6 * double(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

// bench/array_peer.py in a child process; its wall time is the process's (interpreter start-up included).
struct ArrayPeer {
    std::string python;
    std::string script;
    std::string data_file;

    Measure time(const std::string& engine, std::uint32_t population, std::uint32_t generations) const {
        const std::string command = python + " " + script + " " + data_file + " " + std::to_string(population) + " " +
                                    std::to_string(generations) + " --engine " + engine + " 2>&1";
        const double child_cpu_before = children_cpu_seconds();
        const auto started = Clock::now();
        FILE* pipe = popen(command.c_str(), "r");
        if (!pipe) return {0, 0, 0, "could not start " + python};
        std::string output;
        char buffer[512];
        while (std::fgets(buffer, sizeof buffer, pipe)) output += buffer;
        const int status = pclose(pipe);
        Measure m;
        m.process_seconds = std::chrono::duration<double>(Clock::now() - started).count();
        m.cores = (children_cpu_seconds() - child_cpu_before) / m.process_seconds;
        std::istringstream fields(output);
        if (status != 0 || !(fields >> m.loop_rate)) {
            const std::size_t line_end = output.find_last_not_of('\n');
            const std::size_t line_start = output.rfind('\n', line_end);
            const std::size_t from = line_start == std::string::npos ? 0 : line_start + 1;
            return {0, 0, 0, output.substr(from, line_end + 1 - from)};
        }
        return m;
    }
};

// What array_peer.py reads: T, G, m, the start pose, the originals.
void write_problem(const std::string& path, const motion::Reference& reference) {
    std::ofstream out(path);
    out.precision(9);
    out << reference.transforms() << " " << reference.values.size() << " " << reference.largest_increment() << "\n";
    for (float v : reference.start) out << v << " ";
    out << "\n";
    for (float v : reference.values) out << v << " ";
    out << "\n";
    if (!out) throw std::runtime_error("cannot write " + path);
}

// Frame k of the reference as a problem of its own, starting from frame k - 1: a cluster of the clustered layout.
std::vector<WholeMotionCost> frame_costs(const motion::Reference& reference) {
    std::vector<WholeMotionCost> costs;
    const std::uint32_t t_count = reference.transforms();
    for (std::uint32_t k = 0; k < reference.frames; ++k) {
        motion::Reference frame = reference;
        frame.frames = 1;
        frame.values.assign(reference.values.begin() + std::size_t(k) * t_count,
                            reference.values.begin() + std::size_t(k + 1) * t_count);
        if (k > 0) frame.start.assign(reference.values.begin() + std::size_t(k - 1) * t_count, reference.values.begin() + std::size_t(k) * t_count);
        costs.emplace_back(frame);
    }
    return costs;
}

// Runs every engine once per repeat, the engines interleaved, and returns each engine's medians.
std::vector<Measure> interleaved(int repeats, const std::vector<std::function<Measure()>>& engines) {
    std::vector<std::vector<Measure>> runs(engines.size());
    for (int r = 0; r < repeats; ++r)
        for (std::size_t e = 0; e < engines.size(); ++e) runs[e].push_back(engines[e]());
    std::vector<Measure> medians;
    for (const std::vector<Measure>& each : runs) {
        auto pick = [&](double Measure::*field) {
            std::vector<double> values;
            for (const Measure& m : each) values.push_back(m.*field);
            return median(values);
        };
        medians.push_back({pick(&Measure::loop_rate), pick(&Measure::process_seconds), pick(&Measure::cores), each.front().refused});
    }
    return medians;
}

struct Options {
    int repeats = 3;
    bool quick = false;
    bool vulkan = true;
    std::string python = "/usr/bin/python3";
    std::string array_peer = POPENGINE_ARRAY_PEER;
};

struct Engine {
    std::string name;
    std::function<Measure(std::uint32_t population, std::uint32_t generations)> run;
};

void print_header(const Options& options, const std::vector<std::unique_ptr<Backend>>& backends,
                  const std::string& vulkan_device, const Bandwidth& bandwidth, double bytes_per_child) {
    const unsigned threads = std::thread::hardware_concurrency();
    std::cout << "# popengine throughput\n\n"
              << "Machine: " << cpu_model() << " (`lscpu` model name), " << threads << " hardware threads. " << utc_now()
              << ". CPU backend: " << backends[0]->device_description() << "; Vulkan: " << vulkan_device << ". Medians of "
              << options.repeats << " runs, the engines interleaved.\n\n"
              << "Made by `scripts/bench.sh --throughput` (bench/throughput.cpp).\n\n"
              << "Units: **loop children/s** = children bred and costed per second of the generation loop (after the "
              << "initial population); **process** = the whole program's wall time, start-up and the initial population "
              << "included. The yardstick (\"x fast loop\") is bench/peers.cpp's fast plain loop: one thread, -O3 "
              << "-march=native, xoshiro256+ (one 64-bit draw per random number), survivors by std::nth_element, random "
              << "pairs of survivors, both children blended, mutated and costed in one pass over the genes. The naive "
              << "loop (std::mt19937, std::sort, three draws per gene pair) is the yardstick of the first benchmarks. "
              << "NumPy / PyTorch: bench/array_peer.py, the vectorised array GA. \"per core\" divides each rate by the "
              << "cores the engine's process kept busy (a shared machine's other load moves it less).\n\n"
              << "STREAM-like triad, " << threads << " threads: " << fixed(bandwidth.triad_bytes_per_second / 1e9, 1)
              << " GB/s. A child moves " << bytes_per_child << " bytes (its share of the pair's two parent rows read, "
              << "its own row written, and the write's line fill: 3 x 150 x 4), so the triad bounds the loop at "
              << mega(bandwidth.triad_bytes_per_second / bytes_per_child) << " children/s.\n\n";
}

int run(const Options& options) {
    const motion::Reference reference = motion::extract_reference(motion::bundled_walk());
    const std::vector<WholeMotionCost> whole_cost{WholeMotionCost(reference)};
    const std::vector<WholeMotionCost> cluster_costs = frame_costs(reference);
    std::vector<std::unique_ptr<Backend>> backends;
    backends.push_back(make_cpu_backend(0));
    std::string vulkan_device = options.vulkan ? "unavailable" : "not measured (--no-vulkan)";
    if (options.vulkan) {
        try {
            backends.push_back(make_vulkan_backend(std::nullopt));
            vulkan_device = backends.back()->device_description();
        } catch (const std::exception& error) {
            vulkan_device = std::string("unavailable: ") + error.what();
        }
    }
    const ArrayPeer peer{options.python, options.array_peer, "/tmp/popengine_throughput_problem." + std::to_string(getpid())};
    write_problem(peer.data_file, reference);
    const Bandwidth bandwidth = measure_bandwidth(std::size_t(1) << 29, std::thread::hardware_concurrency(), options.repeats);
    const double bytes_per_child = 3.0 * WholeMotionCost(reference).genes() * sizeof(float);
    const double roofline = bandwidth.triad_bytes_per_second / bytes_per_child;
    print_header(options, backends, vulkan_device, bandwidth, bytes_per_child);

    std::vector<Engine> engines;
    for (auto& backend : backends) {
        Backend* b = backend.get();
        engines.push_back({"popengine " + b->name(), [&reference, b](std::uint32_t n, std::uint32_t generations) {
                               return time_popengine(*b, reference, throughput_config(n, generations));
                           }});
    }
    engines.push_back({"fast plain C++ loop (1 thread)", [&](std::uint32_t n, std::uint32_t generations) {
                           return time_loop(fast_ga_loop, whole_cost, n, generations);
                       }});
    engines.push_back({"naive C++ loop (mt19937, 1 thread)", [&](std::uint32_t n, std::uint32_t generations) {
                           return time_loop(naive_ga_loop, whole_cost, n, generations);
                       }});
    for (const char* array : {"numpy", "torch"}) {
        engines.push_back({std::string(array) == "numpy" ? "NumPy" : "PyTorch (CPU)",
                           [&peer, array](std::uint32_t n, std::uint32_t generations) { return peer.time(array, n, generations); }});
    }
    const std::size_t fast = backends.size();   // the yardstick's engine, right after the backends

    std::cout << "## Whole motion (one population, G = 150, blend per gene, mutation 0.05)\n\n"
              << "| N | generations | engine | loop children/s | x fast loop | cores used | x fast loop per core | of the triad bound |\n"
              << "|---|---|---|---|---|---|---|---|\n";
    const std::vector<std::uint32_t> sizes = options.quick ? std::vector<std::uint32_t>{10000}
                                                           : std::vector<std::uint32_t>{10000, 100000, 1000000};
    for (const std::uint32_t n : sizes) {
        const auto generations = std::uint32_t(std::clamp(4e6 / n, 4.0, 400.0));
        std::vector<std::function<Measure()>> runs;
        for (const Engine& engine : engines) {
            // lavapipe is ~5x slower than the CPU backend: fewer generations keep the run short.
            const bool slow = engine.name == "popengine vulkan";
            runs.push_back([&, slow] { return engine.run(n, slow ? std::max(4u, generations / 4) : generations); });
        }
        const std::vector<Measure> measured = interleaved(options.repeats, runs);
        for (std::size_t e = 0; e < engines.size(); ++e) {
            const Measure& m = measured[e];
            std::cout << "| " << n << " | " << generations << " | " << engines[e].name << " | ";
            const double per_core = (m.loop_rate / m.cores) / (measured[fast].loop_rate / measured[fast].cores);
            if (!m.refused.empty()) std::cout << "not run: " << m.refused << " | | | | |\n";
            else std::cout << mega(m.loop_rate) << " | " << fixed(m.loop_rate / measured[fast].loop_rate, 2) << "x | "
                           << fixed(m.cores, 2) << " | " << fixed(per_core, 2) << "x | "
                           << fixed(100.0 * m.loop_rate / roofline, 1) << "% |\n";
        }
        std::cout << std::flush;
    }

    std::cout << "\n## The whole process, N = 10^5 x 100 generations (start-up and the initial population included)\n\n"
              << "| engine | process seconds | process children/s (bred in the loop) | x fast loop | cores used |\n"
              << "|---|---|---|---|---|\n";
    {
        const std::uint32_t n = 100000, generations = options.quick ? 10 : 100;
        const std::vector<Measure> measured = interleaved(options.repeats, {
            [&] { return engines[0].run(n, generations); }, [&] { return engines[fast].run(n, generations); }});
        const double children = double(generations) * (n - n / 2);
        for (std::size_t e = 0; e < measured.size(); ++e) {
            std::cout << "| " << engines[e == 0 ? 0 : fast].name << " | " << fixed(measured[e].process_seconds, 2) << " | "
                      << mega(children / measured[e].process_seconds) << " | "
                      << fixed(measured[1].process_seconds / measured[e].process_seconds, 2) << "x | "
                      << fixed(measured[e].cores, 2) << " |\n";
        }
    }

    std::cout << "\n## The paper's clustered layout: 25 populations x N = 320 x G = 6, 200 generations\n\n"
              << "The plain loops run the same 25 populations (frame k's cost, starting from frame k - 1's pose) one "
              << "after another.\n\n| engine | loop children/s | x fast loop | cores used |\n|---|---|---|---|\n";
    {
        std::vector<std::pair<std::string, Backend*>> clustered{{"popengine cpu", backends[0].get()}};
        std::vector<std::unique_ptr<Backend>> vulkan_modes;
        if (backends.size() > 1) {
            // One submission a generation (lavapipe's default) and two halves, the host pairing and ranking one
            // while the device breeds the other (a GPU's).
            for (const char* overlap : {"0", "1"}) {
                setenv("POPENGINE_VULKAN_OVERLAP", overlap, 1);
                vulkan_modes.push_back(make_vulkan_backend(std::nullopt));
                unsetenv("POPENGINE_VULKAN_OVERLAP");
            }
            clustered.push_back({"popengine vulkan, one submission a generation", vulkan_modes[0].get()});
            clustered.push_back({"popengine vulkan, two halves overlapping host and device", vulkan_modes[1].get()});
        }
        ga::Config config = throughput_config(320, 200);
        config.layout = ga::Layout::clustered;
        std::vector<std::function<Measure()>> runs{[&] { return time_loop(fast_ga_loop, cluster_costs, 320, 200); }};
        for (auto& [name, backend] : clustered) runs.push_back([&, backend = backend] { return time_popengine(*backend, reference, config); });
        const std::vector<Measure> measured = interleaved(options.repeats, runs);
        for (std::size_t e = 0; e < measured.size(); ++e) {
            const std::string name = e == 0 ? "fast plain C++ loop, the 25 populations in turn" : clustered[e - 1].first;
            std::cout << "| " << name << " | " << mega(measured[e].loop_rate) << " | "
                      << fixed(measured[e].loop_rate / measured[0].loop_rate, 2) << "x | " << fixed(measured[e].cores, 2) << " |\n";
        }
    }

    std::cout << "\n## The paper's single run, N = 320 x 100 generations, end to end\n\n| engine | ms |\n|---|---|\n";
    for (auto& backend : backends) {
        for (const ga::Layout layout : {ga::Layout::whole_motion, ga::Layout::clustered}) {
            ga::Config config = throughput_config(320, 100);
            config.layout = layout;
            ga::run(*backend, reference, config);   // warm: pipelines built
            const Measure m = interleaved(std::max(options.repeats, 5), {[&] { return time_popengine(*backend, reference, config); }})[0];
            std::cout << "| popengine " << backend->name() << ", " << ga::to_string(layout) << " | " << fixed(m.process_seconds * 1e3, 1) << " |\n";
        }
    }
    const Measure plain = interleaved(std::max(options.repeats, 5), {[&] { return time_loop(fast_ga_loop, whole_cost, 320, 100); }})[0];
    std::cout << "| fast plain C++ loop, whole | " << fixed(plain.process_seconds * 1e3, 1) << " |\n";
    std::remove(peer.data_file.c_str());
    return 0;
}

}  // namespace
}  // namespace pe::bench

int main(int argc, char** argv) {
    pe::bench::Options options;
    for (int i = 1; i < argc; ++i) {
        const std::string flag = argv[i];
        if (flag == "--quick") options.quick = true;
        else if (flag == "--no-vulkan") options.vulkan = false;
        else if (flag == "--repeats" && i + 1 < argc) options.repeats = std::max(1, std::atoi(argv[++i]));
        else if (flag == "--python" && i + 1 < argc) options.python = argv[++i];
        else if (flag == "--array-peer" && i + 1 < argc) options.array_peer = argv[++i];
        else {
            std::cerr << "usage: popengine_throughput [--repeats K] [--quick] [--no-vulkan] [--python PYTHON] "
                         "[--array-peer bench/array_peer.py]\n";
            return 2;
        }
    }
    try {
        return pe::bench::run(options);
    } catch (const std::exception& error) {
        std::cerr << "popengine_throughput: " << error.what() << "\n";
        return 1;
    }
}
