// Philox4x32-10 (Salmon et al., "Parallel random numbers: as easy as 1, 2, 3", SC'11), the generator of
// Random123 and cuRAND. Counter-based: the four words for (counter, key) are computed, never stored, so any
// element of any population draws its numbers independently and both backends draw the same ones.
#ifndef POPENGINE_KERNELS_PHILOX_H
#define POPENGINE_KERNELS_PHILOX_H
#include "common.h"

const uint PHILOX_M0 = 0xD2511F53u;
const uint PHILOX_M1 = 0xCD9E8D57u;
const uint PHILOX_W0 = 0x9E3779B9u;
const uint PHILOX_W1 = 0xBB67AE85u;

KERNEL_FN uvec4 philox_round(uvec4 ctr, uvec2 key) {
    uint lo0 = PHILOX_M0 * ctr.x;
    uint hi0 = mul_hi(PHILOX_M0, ctr.x);
    uint lo1 = PHILOX_M1 * ctr.z;
    uint hi1 = mul_hi(PHILOX_M1, ctr.z);
    return uvec4(hi1 ^ ctr.y ^ key.x, lo1, hi0 ^ ctr.w ^ key.y, lo0);
}

KERNEL_FN uvec4 philox4x32_10(uvec4 ctr, uvec2 key) {
    ctr = philox_round(ctr, key);
    for (int r = 1; r < 10; ++r) {
        key += uvec2(PHILOX_W0, PHILOX_W1);
        ctr = philox_round(ctr, key);
    }
    return ctr;
}

// The top 24 bits as a float in [0, 1): exactly representable, so both backends agree bit for bit.
KERNEL_FN float philox_unit_float(uint word) {
    return float(word >> 8u) * (1.0f / 16777216.0f);
}

// A uniform float in [-m, m): the GA's initial and mutated genes.
KERNEL_FN float philox_symmetric(uint word, float m) {
    return (2.0f * philox_unit_float(word) - 1.0f) * m;
}

#endif
