// The common subset of GLSL 4.50 and C++ (with GLM) that kernels/ is written in.
// GLSL sees its own built-ins; C++ includes this from host/kernel_math.hpp inside a namespace that
// brings in glm, so `uint`, `uvec4`, `abs`, `sqrt` mean the same thing in both languages.
#ifndef POPENGINE_KERNELS_COMMON_H
#define POPENGINE_KERNELS_COMMON_H

#ifdef __cplusplus
using uint = std::uint32_t;
uint mul_hi(uint a, uint b) { return uint((std::uint64_t(a) * std::uint64_t(b)) >> 32); }
#else
uint mul_hi(uint a, uint b) {
    uint hi;
    uint lo;
    umulExtended(a, b, hi, lo);
    return hi;
}
#endif

#endif
