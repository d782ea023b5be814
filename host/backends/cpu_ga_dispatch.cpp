// Which build of the lane kernels this CPU runs, decided once.
#include "backends/cpu_ga_lanes.hpp"

namespace pe::cpu_lanes {

const LaneKernels& kernels() {
    static const LaneKernels& chosen = [] () -> const LaneKernels& {
        __builtin_cpu_init();
        if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
            __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl")) {
            return avx512::kernels;
        }
        if (__builtin_cpu_supports("avx2")) return avx2::kernels;
        return generic::kernels;
    }();
    return chosen;
}

}  // namespace pe::cpu_lanes
