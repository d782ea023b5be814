// Kernel throughput on both backends in one run, so ratios come from the same machine state: the cost kernel,
// the GA's fused breed kernel (mating + mutation + cost), the initial-population kernels, and the GA's host work
// per generation (sort + pair). Counters: evaluations/s (chromosomes made or costed), genes/s, bytes/s (breed:
// two parents read and the child written, 3 x G x 4 bytes per evaluation). A 1 x 8 x 6 batch measures the round
// trip (dispatch overhead).
//
// Extra flags, taken before Google Benchmark's own:
//   --large              add N = 10^7 and P = 10^4 x 10^3 (several GB of memory; minutes)
//   --ratios_out=FILE    also write the cpu / vulkan table as markdown to FILE
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <numeric>
#include <random>
#include <sstream>

#include "backend.hpp"
#include "ga/pairing.hpp"
#include "thread_pool.hpp"

namespace {

struct Shape {
    std::uint32_t populations, chromosomes, genes;
};

// The sweep: N = 10^2..10^6 for one population at G = 150 (the whole motion) and G = 6 (one cluster), and
// P = 1..10^4 populations of the paper's N = 320 clusters.
const Shape kShapes[] = {
    {1, 100, 150},  {1, 10000, 150}, {1, 100000, 150}, {1, 1000000, 150},
    {1, 100, 6},    {1, 10000, 6},   {1, 1000000, 6},
    {1, 320, 6},    {10, 320, 6},    {100, 320, 6},    {1000, 320, 6},    {10000, 320, 6},
};
const Shape kLargeShapes[] = {{1, 10000000, 6}, {1, 10000000, 150}, {10000, 1000, 6}, {10000, 320, 150}};

std::string shape_name(const Shape& s) {
    std::ostringstream name;
    name << "P" << s.populations << "/N" << s.chromosomes << "/G" << s.genes;
    return name.str();
}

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

void set_rates(benchmark::State& state, double evaluations_per_iteration, std::uint32_t genes, double bytes_per_evaluation) {
    const double evaluations = evaluations_per_iteration * double(state.iterations());
    state.counters["evaluations/s"] = benchmark::Counter(evaluations, benchmark::Counter::kIsRate);
    state.counters["genes/s"] = benchmark::Counter(evaluations * genes, benchmark::Counter::kIsRate);
    state.counters["bytes/s"] = benchmark::Counter(evaluations * bytes_per_evaluation, benchmark::Counter::kIsRate);
}

// A batch ready for the GA kernels: blend with b drawn per gene (blend_rate < 0) or fixed, mutation 0.05, genes in
// [-1, 1), an initial population.
std::unique_ptr<pe::Batch> ga_batch(pe::Backend& backend, const Shape& s, float blend_rate = -1.0f) {
    const pe::BatchShape shape{s.populations, s.chromosomes, s.genes};
    auto batch = backend.create_batch(shape, walk_like_targets(s.populations, s.genes));
    pe::GaParameters parameters;
    parameters.seed = 1;
    parameters.populations.assign(s.populations, {pe::Mating::blend, blend_rate, 0, pe::mutation_threshold(0.05)});
    parameters.gene_ranges.assign(6, 1.0f);
    backend.set_ga_parameters(*batch, parameters);
    std::vector<std::uint32_t> identity(shape.chromosome_count());
    for (std::size_t i = 0; i < identity.size(); ++i) identity[i] = std::uint32_t(i % s.chromosomes);
    std::vector<float> costs(shape.chromosome_count());
    backend.write_initial_population(*batch, identity, costs);
    return batch;
}

void bench_cost(benchmark::State& state, pe::Backend* backend, Shape s) {
    const pe::BatchShape shape{s.populations, s.chromosomes, s.genes};
    auto batch = backend->create_batch(shape, walk_like_targets(s.populations, s.genes));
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
    set_rates(state, double(shape.chromosome_count()), s.genes, s.genes * 4.0);
}

// The GA's generation: keep the best 50% (slots 0..N/2-1 here), every other slot a child of a random pair of
// distinct survivors, siblings sharing a pair as ga::run makes them.
std::vector<pe::ChildRecord> realistic_children(const Shape& s) {
    const std::uint32_t kept = s.chromosomes / 2;
    std::mt19937 rng(3);
    std::uniform_int_distribution<std::uint32_t> survivor(0, kept - 1);
    std::vector<pe::ChildRecord> children;
    children.reserve(std::size_t(s.populations) * (s.chromosomes - kept));
    for (std::uint32_t p = 0; p < s.populations; ++p) {
        std::uint32_t father = 0, mother = 0;
        for (std::uint32_t j = 0; j < s.chromosomes - kept; ++j) {
            if (j % 2 == 0) {
                father = survivor(rng);
                do mother = survivor(rng);
                while (mother == father);
            }
            children.push_back({p, kept + j, father, mother, j});
        }
    }
    return children;
}

bool breeding_fits(pe::Backend& backend, const Shape& s) {
    return std::uint64_t(s.chromosomes) * s.genes * 4 <= backend.limits().max_allocation_bytes;
}

// blend_rate < 0: b drawn per gene (the paper's blending); a fixed b still draws its word (kernels/ga_ops.h), so
// the two differ by the conversion and the blend's multiplies only.
void bench_breed(benchmark::State& state, pe::Backend* backend, Shape s, float blend_rate) {
    if (!breeding_fits(*backend, s)) {
        state.SkipWithError("a population exceeds one buffer: breeding reads across a whole population");
        for (auto _ : state) {
        }
        return;
    }
    auto batch = ga_batch(*backend, s, blend_rate);
    const std::vector<pe::ChildRecord> children = realistic_children(s);
    std::vector<float> child_costs(children.size());
    std::uint32_t generation = 1;
    backend->breed(*batch, generation++, children, child_costs);
    for (auto _ : state) {
        backend->breed(*batch, generation++, children, child_costs);
        benchmark::DoNotOptimize(child_costs.data());
    }
    set_rates(state, double(children.size()), s.genes, 3.0 * s.genes * 4);
}

// Generating and costing a round of initial candidates (not stored), and writing the chosen population.
void bench_initial(benchmark::State& state, pe::Backend* backend, Shape s, bool write) {
    auto batch = ga_batch(*backend, s);
    const std::uint64_t count = std::uint64_t(s.populations) * s.chromosomes;
    std::vector<float> costs(count);
    std::vector<std::uint32_t> chosen(count);
    for (std::size_t i = 0; i < chosen.size(); ++i) chosen[i] = std::uint32_t(i % s.chromosomes);
    std::uint32_t round = 0;
    for (auto _ : state) {
        if (write) backend->write_initial_population(*batch, chosen, costs);
        else backend->score_initial_candidates(*batch, round++, costs);
        benchmark::DoNotOptimize(costs.data());
    }
    set_rates(state, double(count), s.genes, write ? s.genes * 4.0 : 0.0);
}

// Philox4x32-10 blocks (four words each): the initial genes, the pairs' draws and the start of each pair's gene
// stream (kernels/ga_ops.h).
void bench_philox(benchmark::State& state, pe::Backend* backend, std::uint32_t blocks) {
    std::uint32_t stream = 0;
    for (auto _ : state) {
        const std::vector<std::uint32_t> words = backend->philox_blocks(1, {0, stream++, 0, 0}, blocks);
        benchmark::DoNotOptimize(words.data());
    }
    state.counters["words/s"] = benchmark::Counter(4.0 * blocks * double(state.iterations()), benchmark::Counter::kIsRate);
}

// ga::run's host work per generation over all cores: rank each population's costs best first (ties by slot),
// choose random pairs among the kept half, and lay out the child records.
void bench_sort_pair(benchmark::State& state, pe::ThreadPool* threads, Shape s) {
    const std::uint32_t n = s.chromosomes;
    const std::uint32_t kept = n / 2;
    std::vector<float> costs(std::size_t(s.populations) * n);
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> value(0.0f, 10.0f);
    for (float& c : costs) c = value(rng);
    std::vector<std::uint32_t> order(costs.size());
    std::vector<pe::ChildRecord> children(std::size_t(s.populations) * (n - kept));
    std::uint32_t generation = 1;
    for (auto _ : state) {
        threads->parallel_for(s.populations, [&](std::uint64_t begin, std::uint64_t end) {
            std::vector<float> kept_costs(kept);
            for (std::uint64_t p = begin; p < end; ++p) {
                const float* c = costs.data() + p * n;
                std::uint32_t* o = order.data() + p * n;
                std::iota(o, o + n, 0u);
                std::sort(o, o + n, [&](std::uint32_t a, std::uint32_t b) { return c[a] < c[b] || (c[a] == c[b] && a < b); });
                for (std::uint32_t i = 0; i < kept; ++i) kept_costs[i] = c[o[i]];
                pe::ga::HostStream random(1, 0, std::uint32_t(p), pe::kernel::stream_tag(generation, pe::kernel::PURPOSE_PAIRING));
                const auto pairs = pe::ga::choose_pairs(pe::ga::Pairing::random, kept_costs, c[o[kept]], (n - kept + 1) / 2, 2, random);
                for (std::uint32_t j = 0; j < n - kept; ++j) {
                    children[p * (n - kept) + j] = {std::uint32_t(p), o[kept + j], o[pairs[j / 2].first], o[pairs[j / 2].second], j};
                }
            }
        });
        ++generation;
        benchmark::DoNotOptimize(children.data());
    }
    set_rates(state, double(children.size()), s.genes, 0.0);
}

// The console output as usual, and each case's real time per iteration kept for the cpu / vulkan table.
class RatioReporter : public benchmark::ConsoleReporter {
public:
    void ReportRuns(const std::vector<Run>& runs) override {
        for (const Run& run : runs) {
            if (run.error_occurred) continue;
            const bool median = run.run_type == Run::RT_Aggregate && run.aggregate_name == "median";
            if (run.run_type == Run::RT_Aggregate && !median) continue;
            const std::string name = run.run_name.str();
            if (median || !seconds_.count(name)) seconds_[name] = run.GetAdjustedRealTime();
        }
        ConsoleReporter::ReportRuns(runs);
    }
    // One row per case measured on both backends: the times and cpu throughput / vulkan throughput.
    std::string ratio_table() const {
        std::ostringstream out;
        out << "| case | cpu time | vulkan time | cpu / vulkan throughput |\n|---|---|---|---|\n";
        for (const auto& [name, cpu] : seconds_) {
            const auto at = name.find("/cpu/");
            if (at == std::string::npos) continue;
            const std::string vulkan_name = name.substr(0, at) + "/vulkan/" + name.substr(at + 5);
            const auto vulkan = seconds_.find(vulkan_name);
            if (vulkan == seconds_.end()) continue;
            out << "| " << name.substr(0, at) << "/" << name.substr(at + 5) << " | " << std::setprecision(4) << cpu << " us | "
                << vulkan->second << " us | " << std::fixed << std::setprecision(2) << vulkan->second / cpu << std::defaultfloat
                << " |\n";
        }
        return out.str();
    }

private:
    std::map<std::string, double> seconds_;
};

}  // namespace

int main(int argc, char** argv) {
    bool large = false;
    std::string ratios_out;
    std::vector<char*> passed_on;
    for (int i = 0; i < argc; ++i) {
        if (std::strcmp(argv[i], "--large") == 0) large = true;
        else if (std::strncmp(argv[i], "--ratios_out=", 13) == 0) ratios_out = argv[i] + 13;
        else passed_on.push_back(argv[i]);
    }
    int passed_count = int(passed_on.size());
    benchmark::Initialize(&passed_count, passed_on.data());

    std::vector<Shape> shapes(std::begin(kShapes), std::end(kShapes));
    if (large) shapes.insert(shapes.end(), std::begin(kLargeShapes), std::end(kLargeShapes));
    std::vector<std::unique_ptr<pe::Backend>> backends;
    backends.push_back(pe::make_cpu_backend(0));
    try {
        backends.push_back(pe::make_vulkan_backend(std::nullopt));
    } catch (const std::exception& error) {
        std::cerr << "popengine_bench: Vulkan backend unavailable (" << error.what() << "); CPU only\n";
    }
    auto add = [](const std::string& name, auto&&... arguments) {
        benchmark::RegisterBenchmark(name.c_str(), arguments...)->Unit(benchmark::kMicrosecond)->UseRealTime();
    };
    for (auto& backend : backends) {
        benchmark::AddCustomContext("backend." + backend->name(), backend->device_description());
        const std::string b = "/" + backend->name() + "/";
        add("cost" + b + "P1/N8/G6", bench_cost, backend.get(), Shape{1, 8, 6});
        add("philox" + b + "blocks1M", bench_philox, backend.get(), 1u << 20);
        for (const Shape& s : shapes) {
            // Vulkan: lavapipe's 2 GiB heap holds a batch of at most ~3 x 10^8 genes with its costs.
            if (backend->name() == "vulkan" && std::uint64_t(s.populations) * s.chromosomes * s.genes > 300000000ull) continue;
            add("cost" + b + shape_name(s), bench_cost, backend.get(), s);
            add("breed" + b + shape_name(s), bench_breed, backend.get(), s, -1.0f);
            if (s.populations == 1 && s.genes == 150) add("breed_fixed_b" + b + shape_name(s), bench_breed, backend.get(), s, 0.5f);
            add("init_score" + b + shape_name(s), bench_initial, backend.get(), s, false);
            add("init_write" + b + shape_name(s), bench_initial, backend.get(), s, true);
        }
    }
    for (const Shape& s : shapes) {
        if (s.genes == 6) add("host_sort_pair/" + shape_name(s), bench_sort_pair, &backends[0]->threads(), s);
    }

    RatioReporter reporter;
    benchmark::RunSpecifiedBenchmarks(&reporter);
    benchmark::Shutdown();
    const std::string table = reporter.ratio_table();
    std::cout << "\ncpu / vulkan, same run (real time per iteration):\n" << table;
    if (!ratios_out.empty()) {
        std::ofstream out(ratios_out);
        out << table;
        if (!out) {
            std::cerr << "popengine_bench: cannot write " << ratios_out << "\n";
            return 1;
        }
    }
    return 0;
}
