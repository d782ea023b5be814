// What the GA optimises when it is not the walk: a problem's cost kernel (problem_kernels.hpp), the length of its
// chromosomes, the range of their genes and the data its kernel reads. As in pagmo2, the problem is separate
// from the algorithm (ga::Engine) and from where it runs (the Backend).
#pragma once
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "../problem_kernels.hpp"

namespace pe::ga {

struct Problem {
    const ProblemKernels* kernels = nullptr;
    std::uint32_t genes = 0;     // G
    float gene_range = 0;        // m: initial and mutated genes are uniform in [-m, m)
    // PROBLEM_DATA(i): one row every population reads; may be empty (the kernel then sees one 0). The kernel must
    // read no further than the row; validate() refuses a row shorter than its PROBLEM_DATA_LENGTH says.
    std::vector<float> data;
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

}  // namespace pe::ga
