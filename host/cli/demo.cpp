// `popengine demo`: evaluates the cost of a random batch on the CPU and Vulkan backends and reports throughput
// and how far the two backends' costs are apart.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <numbers>

#include "../backend.hpp"
#include "commands.hpp"
#include "flags.hpp"
#include "../kernel_math.hpp"

namespace pe::cli {
namespace {

// A walking-like reference of `frames` x 6 transforms (waist z and y, hips and knees), as a stand-in until the
// demo reads the bundled motion capture.
Targets synthetic_walk(std::uint32_t frames, std::uint32_t transforms, std::uint32_t populations) {
    Targets targets;
    targets.transforms = transforms;
    targets.genes = frames * transforms;
    targets.rows.assign(transforms, 0.0f);
    for (std::uint32_t f = 0; f < frames; ++f) {
        const double phase = 2.0 * std::numbers::pi * f / frames;
        for (std::uint32_t t = 0; t < transforms; ++t) {
            const double shift = (t % 2) * std::numbers::pi;
            targets.rows.push_back(float(t < 2 ? 1.5 * f + std::sin(phase + shift) : 25.0 * std::sin(phase + shift)));
        }
    }
    targets.row_of_population.assign(populations, 0);
    return targets;
}

std::vector<float> philox_genes(const BatchShape& shape, std::uint64_t seed, float magnitude) {
    std::vector<float> genes(shape.chromosome_count() * shape.genes);
    const glm::uvec2 key(std::uint32_t(seed), std::uint32_t(seed >> 32));
    for (std::uint64_t i = 0; i < genes.size(); i += 4) {
        glm::uvec4 words = kernel::philox4x32_10(glm::uvec4(std::uint32_t(i), std::uint32_t(i >> 32), 0u, 0u), key);
        for (std::uint64_t w = 0; w < 4 && i + w < genes.size(); ++w) genes[i + w] = kernel::philox_symmetric(words[w], magnitude);
    }
    return genes;
}

struct Measured {
    std::vector<float> costs;
    double median_seconds = 0;
};

Measured measure(Backend& backend, const BatchShape& shape, const Targets& targets, const std::vector<float>& genes,
                 int repeats) {
    auto batch = backend.create_batch(shape, targets);
    backend.write_genes(*batch, genes);
    Measured result;
    result.costs.resize(shape.chromosome_count());
    backend.evaluate(*batch, result.costs);   // first use builds the pipeline and compiles the shader
    std::vector<double> seconds;
    for (int r = 0; r < repeats; ++r) {
        auto start = std::chrono::steady_clock::now();
        backend.evaluate(*batch, result.costs);
        seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
    std::sort(seconds.begin(), seconds.end());
    result.median_seconds = seconds[seconds.size() / 2];
    return result;
}

}  // namespace

int run_demo(int argc, char** argv) {
    using Kind = Flag::Kind;
    Flags flags("demo", "Cost evaluation of a random batch (a walking cycle's increments) on each backend.",
                {
                    {"populations", Kind::integer, "1", "independent populations in the batch", 1, 1e5},
                    {"chromosomes", Kind::integer, "100000", "chromosomes per population", 1, 1e8},
                    {"frames", Kind::integer, "25", "frames per chromosome (genes = frames x 6)", 1, 1000},
                    {"repeats", Kind::integer, "5", "timed evaluations; the median is reported", 1, 1000},
                    {"backend", Kind::choice, "both", "which backends to run", 0, 0, {"both", "cpu", "vulkan", "auto"}},
                    {"seed", Kind::integer, "1", "seed of the random genes", 0, 9.2e18},
                });
    flags.parse(argc, argv, 2);
    if (flags.help_requested()) {
        std::cout << flags.help();
        return 0;
    }
    const std::uint32_t transforms = 6;
    const BatchShape shape{std::uint32_t(flags.integer("populations")), std::uint32_t(flags.integer("chromosomes")),
                           std::uint32_t(flags.integer("frames")) * transforms};
    const Targets targets = synthetic_walk(shape.genes / transforms, transforms, shape.populations);
    const std::vector<float> genes = philox_genes(shape, std::uint64_t(flags.integer("seed")), 3.0f);

    std::vector<std::unique_ptr<Backend>> backends;
    const std::string& choice = flags.text("backend");
    if (choice == "both" || choice == "cpu") backends.push_back(make_cpu_backend(0));
    if (choice == "both" || choice == "vulkan") backends.push_back(make_vulkan_backend(std::nullopt));
    if (choice == "auto") backends.push_back(make_backend({BackendChoice::automatic, std::nullopt, 0}, std::cerr));

    std::cout << "batch " << shape.to_string() << " (populations x chromosomes x genes), cost "
              << to_string(targets.cost) << "\n";
    std::vector<Measured> results;
    for (auto& backend : backends) {
        results.push_back(measure(*backend, shape, targets, genes, int(flags.integer("repeats"))));
        const Measured& m = results.back();
        const double genes_per_second = double(shape.chromosome_count()) * shape.genes / m.median_seconds;
        std::cout << std::left << std::setw(7) << backend->name() << " " << backend->device_description() << "\n"
                  << "        cost evaluation " << std::fixed << std::setprecision(3) << m.median_seconds * 1e3
                  << " ms median: " << std::setprecision(1) << genes_per_second / 1e6 << " Mgenes/s, "
                  << double(shape.chromosome_count()) / m.median_seconds / 1e6 << " M chromosomes/s\n";
    }
    if (results.size() == 2) {
        double largest = 0;
        for (std::size_t i = 0; i < results[0].costs.size(); ++i) {
            largest = std::max(largest, double(std::abs(results[0].costs[i] - results[1].costs[i])));
        }
        std::cout << "largest |cpu - vulkan| cost difference: " << std::scientific << largest << "\n";
    }
    return 0;
}

}  // namespace pe::cli
