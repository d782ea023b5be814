// Which build of the lane kernels this CPU runs, decided once.
#include "backends/cpu_ga_lanes.hpp"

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

const LaneKernels& lanes_for(const ProblemKernels& problem) {
    static const std::size_t chosen = widest_lane_build();
    return *problem.lanes[chosen];
}

}  // namespace pe::cpu_lanes
