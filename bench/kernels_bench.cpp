// Kernel throughput on both backends in one run, so ratios come from the same machine state. Counters:
// genes/s and chromosomes/s per case; a 1 x 8 x 6 batch measures the round trip (dispatch overhead).
#include <benchmark/benchmark.h>

#include <iostream>
#include <memory>
#include <random>

#include "backend.hpp"

namespace {

struct CostCase {
    std::uint32_t populations, chromosomes, genes;
};

const CostCase kCostCases[] = {
    {1, 8, 6},          // round trip: nothing to compute
    {1, 320, 150},      // the paper's Table 2 population, whole motion
    {375, 320, 6},      // Table 2's 15 settings x 25 trials of one cluster
    {1, 100000, 150},
    {1, 1000000, 150},
    {10000, 100, 6},
};

pe::Targets walk_like_targets(std::uint32_t populations, std::uint32_t genes) {
    pe::Targets targets;
    targets.transforms = 6;
    targets.genes = genes;
    targets.rows.resize(6 + genes);
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> value(-30.0f, 30.0f);
    for (float& v : targets.rows) v = value(rng);
    targets.row_of_population.assign(populations, 0);
    return targets;
}

void bench_cost(benchmark::State& state, pe::Backend* backend, CostCase c) {
    const pe::BatchShape shape{c.populations, c.chromosomes, c.genes};
    auto batch = backend->create_batch(shape, walk_like_targets(c.populations, c.genes));
    std::vector<float> genes(shape.chromosome_count() * shape.genes);
    std::mt19937 rng(1);
    std::uniform_real_distribution<float> value(-3.0f, 3.0f);
    for (float& g : genes) g = value(rng);
    backend->write_genes(*batch, genes);
    std::vector<float> costs(shape.chromosome_count());
    backend->evaluate(*batch, costs);   // pipeline build and shader compile stay out of the timing
    for (auto _ : state) {
        backend->evaluate(*batch, costs);
        benchmark::DoNotOptimize(costs.data());
    }
    const double chromosomes = double(shape.chromosome_count()) * state.iterations();
    state.counters["genes/s"] = benchmark::Counter(chromosomes * shape.genes, benchmark::Counter::kIsRate);
    state.counters["chromosomes/s"] = benchmark::Counter(chromosomes, benchmark::Counter::kIsRate);
    state.counters["bytes/s"] = benchmark::Counter(chromosomes * shape.genes * 4, benchmark::Counter::kIsRate);
}

}  // namespace

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    std::vector<std::unique_ptr<pe::Backend>> backends;
    backends.push_back(pe::make_cpu_backend(0));
    try {
        backends.push_back(pe::make_vulkan_backend(std::nullopt));
    } catch (const std::exception& error) {
        std::cerr << "popengine_bench: Vulkan backend unavailable (" << error.what() << "); CPU only\n";
    }
    for (auto& backend : backends) {
        benchmark::AddCustomContext("backend." + backend->name(), backend->device_description());
        for (const CostCase& c : kCostCases) {
            const std::string name = "cost/" + backend->name() + "/P" + std::to_string(c.populations) + "/N" +
                                     std::to_string(c.chromosomes) + "/G" + std::to_string(c.genes);
            benchmark::RegisterBenchmark(name.c_str(), bench_cost, backend.get(), c)->Unit(benchmark::kMicrosecond)->UseRealTime();
        }
    }
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
