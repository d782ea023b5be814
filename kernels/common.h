// The common subset of GLSL 4.50 and C++ (with GLM) that kernels/ is written in.
// GLSL sees its own built-ins; C++ includes this from host/kernel_math.hpp inside a namespace that
// brings in glm, so `uint`, `uvec4`, `abs`, `sqrt` mean the same thing in both languages.
#ifndef POPENGINE_KERNELS_COMMON_H
#define POPENGINE_KERNELS_COMMON_H

// Every kernel function is declared KERNEL_FN: `inline` in C++, where headers are included by many translation
// units; nothing in GLSL, which has no `inline`.
#ifndef KERNEL_FN
#ifdef __cplusplus
#define KERNEL_FN inline
#else
#define KERNEL_FN
#endif
#endif

// Parameters a function writes: `out` / `inout` in GLSL, references in C++.
#ifdef __cplusplus
#define KERNEL_OUT(T) T&
#define KERNEL_INOUT(T) T&
#else
#define KERNEL_OUT(T) out T
#define KERNEL_INOUT(T) inout T
#endif

// GLSL `precise`: a device must not fuse the multiply-adds of a value so marked, as the C++ (built with
// -ffp-contract=off) does not, or the backends would differ in the last bit.
#ifdef __cplusplus
#define KERNEL_PRECISE
#else
#define KERNEL_PRECISE precise
#endif

#ifdef __cplusplus
using uint = std::uint32_t;
KERNEL_FN uint mul_hi(uint a, uint b) { return uint((std::uint64_t(a) * std::uint64_t(b)) >> 32); }
#else
KERNEL_FN uint mul_hi(uint a, uint b) {
    uint hi;
    uint lo;
    umulExtended(a, b, hi, lo);
    return hi;
}
#endif

#endif
