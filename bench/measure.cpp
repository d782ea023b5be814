#include "measure.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <sstream>

namespace pe::bench {

double median(std::vector<double> values) {
    std::sort(values.begin(), values.end());
    return values.empty() ? 0.0 : values[values.size() / 2];
}

std::string fixed(double value, int digits) {
    std::ostringstream out;
    out << std::fixed << std::setprecision(digits) << value;
    return out.str();
}

std::string si(double value) {
    const char* units[] = {"", " k", " M", " G"};
    int u = 0;
    while (value >= 1000.0 && u < 3) {
        value /= 1000.0;
        ++u;
    }
    return fixed(value, value < 10 ? 2 : value < 100 ? 1 : 0) + units[u];
}

std::string cpu_model() {
    std::ifstream cpuinfo("/proc/cpuinfo");
    std::string line;
    while (std::getline(cpuinfo, line)) {
        if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
    }
    return "unknown";
}

std::string utc_now() {
    const std::time_t now = std::time(nullptr);
    char text[32];
    std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
    return text;
}

double process_cpu_seconds() {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return double(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
           1e-6 * double(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

GaTiming time_ga_run(Backend& backend, const motion::Reference& reference, const ga::Config& config) {
    using Clock = std::chrono::steady_clock;
    Clock::time_point loop_start, loop_end;
    std::uint32_t last_generation = 0;
    const double cpu_before = process_cpu_seconds();
    const auto started = Clock::now();
    const ga::Result result = ga::run(backend, reference, config, [&](std::uint32_t generation, std::uint32_t) {
        const auto now = Clock::now();
        if (generation == 0) loop_start = now;
        loop_end = now;
        last_generation = generation;
    });
    const double wall = std::chrono::duration<double>(Clock::now() - started).count();
    const double loop_seconds = std::chrono::duration<double>(loop_end - loop_start).count();
    GaTiming timing;
    timing.loop_rate = double(last_generation) * config.children() * result.populations.size() / loop_seconds;
    timing.run_rate = double(result.evaluations) / wall;
    timing.cores = (process_cpu_seconds() - cpu_before) / wall;
    timing.run_seconds = wall;
    return timing;
}

ga::Config throughput_config(std::uint32_t population, std::uint32_t generations) {
    ga::Config config;
    config.population = population;
    config.layout = ga::Layout::whole_motion;
    config.acceptable_cost = 0.0;
    config.max_generations = generations;
    return config;
}

}  // namespace pe::bench
