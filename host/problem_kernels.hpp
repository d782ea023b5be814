// A GA problem's cost kernel as both backends run it: compiled from one kernel header (kernels/problems/, or a
// user's) by popengine_add_problem() (cmake/popengine_problem.cmake) into SPIR-V for the Vulkan backend and
// into lane builds for the CPU backend.
#pragma once
#include <cstdint>
#include <span>

namespace pe {

namespace cpu_lanes {
struct LaneKernels;
}

// Held by address (Targets::problem, the Vulkan backend's shaders per problem): one must live as long as the
// program, as popengine_add_problem's do (function-local statics).
struct ProblemKernels {
    const char* name;
    std::span<const std::uint32_t> cost;      // shaders/cost.comp with this problem
    std::span<const std::uint32_t> initial;   // shaders/ga_init.comp
    std::span<const std::uint32_t> breed;     // shaders/ga_breed.comp
    // The CPU backend's lane builds: AVX-512, AVX2, x86-64; cpu_lanes::lanes_for() picks one.
    const cpu_lanes::LaneKernels* lanes[3];
    // The length of the data row the kernel reads for chromosomes of `genes` genes (its PROBLEM_DATA_LENGTH,
    // docs/kernels.md); 0 where it reads none or does not say.
    std::uint32_t (*data_length)(std::uint32_t genes, std::uint32_t transforms);
};

namespace problems {
// The built-in problems (kernels/problems/).
const ProblemKernels& walk();
const ProblemKernels& sphere();
const ProblemKernels& rastrigin();
const ProblemKernels& rosenbrock();
const ProblemKernels& ackley();
}  // namespace problems

}  // namespace pe
