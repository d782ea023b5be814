// What the GA optimises when it is not the walk: a problem's cost kernel (problem_kernels.hpp), the length of its
// chromosomes, the range of their genes and the data its kernel reads. As in pagmo2, the problem is separate
// from the algorithm (ga::Engine) and from where it runs (the Backend).
#pragma once
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "../problem_kernels.hpp"

namespace pe::ga {

struct Problem {
    // A cost the host computes, for a problem not worth a kernel: costs[i] of chromosome i of `genes`
    // [chromosome][gene], costs.size() x G floats, handed over to keep (a binding may wrap them without a copy).
    using HostCost = std::function<void(std::vector<float> genes, std::uint32_t genes_per_chromosome,
                                        std::span<float> costs)>;

    const ProblemKernels* kernels = nullptr;
    std::uint32_t genes = 0;     // G
    float gene_range = 0;        // m: initial and mutated genes are uniform in [-m, m)
    // PROBLEM_DATA(i): one row every population reads; may be empty (the kernel then sees one 0). The kernel must
    // read no further than the row; validate() refuses a row shorter than its PROBLEM_DATA_LENGTH says.
    std::vector<float> data;
    // With a host cost the kernels only breed: the engine costs every chromosome again on the host, under `name`
    // (what tells checkpoints of two host costs apart, and what its errors say).
    HostCost host_cost;
    std::string name;
    // Throws InputError naming the first impossible value.
    void validate() const;
};

// The built-in benchmarks (kernels/problems/) on their usual domains, and where their minimum 0 lies:
//     sphere      [-5.12, 5.12)^G      x* = 0
//     rastrigin   [-5.12, 5.12)^G      x* = 0
//     rosenbrock  [-2.048, 2.048)^G    x* = 1 (G >= 2)
//     ackley      [-32.768, 32.768)^G  x* = 0
struct Benchmark {
    std::string_view name;
    const ProblemKernels& (*kernels)();
    float gene_range;
    float optimum;   // every coordinate of x*
};
const std::vector<Benchmark>& benchmarks();
// The benchmark called `name`; InputError listing the names for any other.
const Benchmark& benchmark(std::string_view name);
Problem benchmark_problem(std::string_view name, std::uint32_t genes);
// A problem costed by `cost` on the host, bred by the sphere's kernels (whose costs it replaces).
Problem host_cost_problem(std::string name, std::uint32_t genes, float gene_range, Problem::HostCost cost);

}  // namespace pe::ga
