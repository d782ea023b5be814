// The lane vocabulary: the GA kernels are written over lane_float / lane_uint / lane_mask, values that one
// invocation holds for each of the children it works on side by side. In GLSL, and in the C++ scalar build
// (host/kernel_math.hpp), a lane is one value and these are float, uint and bool; the CPU backend's lane build
// (host/backends/cpu_ga_lanes.hpp) defines KERNEL_LANES and makes them SIMD vectors with the same functions.
// Values that are the same for every lane (a population's settings, a gene index) stay plain float and uint.
#ifndef POPENGINE_KERNELS_LANES_H
#define POPENGINE_KERNELS_LANES_H
#include "common.h"

#ifndef KERNEL_LANES
#ifdef __cplusplus
using lane_float = float;
using lane_uint = uint;
using lane_mask = bool;
#else
#define lane_float float
#define lane_uint uint
#define lane_mask bool
#endif

KERNEL_FN lane_float lane_select(lane_mask m, lane_float a, lane_float b) { return m ? a : b; }
KERNEL_FN lane_uint lane_select(lane_mask m, lane_uint a, lane_uint b) { return m ? a : b; }
KERNEL_FN bool lane_any(lane_mask m) { return m; }
KERNEL_FN lane_float lanes_f(float x) { return x; }
KERNEL_FN lane_uint lanes_u(uint x) { return x; }
KERNEL_FN lane_float lane_to_float(lane_uint x) { return float(x); }
KERNEL_FN lane_uint lane_to_uint(lane_float x) { return uint(x); }
KERNEL_FN lane_uint lane_float_to_bits(lane_float x) { return floatBitsToUint(x); }
KERNEL_FN lane_float lane_bits_to_float(lane_uint x) { return uintBitsToFloat(x); }
// The 64-bit product of a and b as its high and low words (GLSL's umulExtended).
KERNEL_FN void lane_mul_wide(uint a, lane_uint b, KERNEL_OUT(lane_uint) high, KERNEL_OUT(lane_uint) low) {
    high = mul_hi(a, b);
    low = a * b;
}
KERNEL_FN lane_uint lane_min(lane_uint a, lane_uint b) { return min(a, b); }
KERNEL_FN lane_uint lane_max(lane_uint a, lane_uint b) { return max(a, b); }
KERNEL_FN lane_float lane_min(lane_float a, lane_float b) { return min(a, b); }
KERNEL_FN lane_float lane_max(lane_float a, lane_float b) { return max(a, b); }
KERNEL_FN lane_float lane_floor(lane_float x) { return floor(x); }
// An estimate only: kernels use it where an exact check follows, so builds may compute it differently.
KERNEL_FN lane_float lane_log2(lane_float x) { return log2(x); }
#endif

#endif
