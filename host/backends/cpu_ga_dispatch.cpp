// Which build of the lane kernels this CPU runs, decided once.
#include "cpu_ga_lanes.hpp"

#include <iterator>
#include <string>

#include "../errors.hpp"

namespace pe::cpu_lanes {

namespace {

// Index into ProblemKernels::lanes.
std::size_t widest_lane_build() {
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
        __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl")) {
        return 0;
    }
    return __builtin_cpu_supports("avx2") ? 1 : 2;
}

}  // namespace

// A problem built with POPENGINE_HOST_LANES_ONLY has one build: the CPU may run it if it is no wider than the
// widest this CPU has.
const LaneKernels& lanes_for(const ProblemKernels& problem) {
    static const std::size_t widest = widest_lane_build();
    for (std::size_t build = widest; build < std::size(problem.lanes); ++build) {
        if (problem.lanes[build]) return *problem.lanes[build];
    }
    throw InputError(std::string("problem '") + problem.name + "' was built (POPENGINE_HOST_LANES_ONLY) for an "
                     "instruction set this CPU lacks: rebuild it without that option");
}

}  // namespace pe::cpu_lanes
