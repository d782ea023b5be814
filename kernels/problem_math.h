// Transcendental functions for problem kernels, built from + - * floor and exponent bits only, every step
// KERNEL_PRECISE: a GPU's cos / exp and the C++ library's differ in the last bits, these give the same bits on
// every backend whose + - * round single precision as IEEE 754 does (lavapipe and the CPU lane builds; a GPU's
// division and sqrt, which the walk's and Ackley's costs use, need not be correctly rounded).
#ifndef POPENGINE_KERNELS_PROBLEM_MATH_H
#define POPENGINE_KERNELS_PROBLEM_MATH_H
#include "common.h"
#include "lanes.h"

// cos(2 pi x) for finite x, to about 1e-7: x reduced to c in [0, 1/8] turn by the symmetries of cosine, then a
// Taylor polynomial of cos or sin (angle <= pi / 4, so the first dropped terms are below 3e-8).
KERNEL_FN lane_float portable_cos_turns(lane_float x) {
    KERNEL_PRECISE lane_float r = x - lane_floor(x + 0.5f);             // [-1/2, 1/2): cos(2 pi r) = cos(2 pi x)
    lane_float a = abs(r);
    lane_mask far = a > 0.25f;                                          // cos(2 pi a) = -cos(2 pi (1/2 - a))
    KERNEL_PRECISE lane_float b = lane_select(far, 0.5f - a, a);        // [0, 1/4]
    lane_mask near_quarter = b > 0.125f;                                // cos(2 pi b) = sin(2 pi (1/4 - b))
    KERNEL_PRECISE lane_float c = lane_select(near_quarter, 0.25f - b, b);
    KERNEL_PRECISE lane_float angle = c * 6.28318531f;
    KERNEL_PRECISE lane_float z = angle * angle;
    KERNEL_PRECISE lane_float cosine = z * 2.48015873e-5f - 1.38888889e-3f;
    cosine = cosine * z + 4.16666667e-2f;
    cosine = cosine * z - 0.5f;
    cosine = cosine * z + 1.0f;
    KERNEL_PRECISE lane_float sine = z * 2.75573192e-6f - 1.98412698e-4f;
    sine = sine * z + 8.33333333e-3f;
    sine = sine * z - 1.66666667e-1f;
    sine = sine * z + 1.0f;
    sine = sine * angle;
    lane_float value = lane_select(near_quarter, sine, cosine);
    return lane_select(far, -value, value);
}

// e^x for x in [-87, 88], to about 1e-7 relative: e^x = 2^k e^f with k = floor(x log2 e) and f in [0, ln 2),
// e^f by its Taylor polynomial to f^9, 2^k made from exponent bits.
KERNEL_FN lane_float portable_exp(lane_float x) {
    KERNEL_PRECISE lane_float y = x * 1.44269504f;
    lane_float k = lane_min(lane_max(lane_floor(y), lanes_f(-126.0f)), lanes_f(127.0f));
    KERNEL_PRECISE lane_float f = (y - k) * 0.693147181f;
    KERNEL_PRECISE lane_float p = f * 2.75573192e-6f + 2.48015873e-5f;
    p = p * f + 1.98412698e-4f;
    p = p * f + 1.38888889e-3f;
    p = p * f + 8.33333333e-3f;
    p = p * f + 4.16666667e-2f;
    p = p * f + 1.66666667e-1f;
    p = p * f + 0.5f;
    p = p * f + 1.0f;
    p = p * f + 1.0f;
    KERNEL_PRECISE lane_float biased = k + 127.0f;
    lane_float scale = lane_bits_to_float(lane_to_uint(biased) << 23u);
    KERNEL_PRECISE lane_float value = p * scale;
    return value;
}

#endif
