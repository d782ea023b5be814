// Philox4x32-10 (Salmon et al., "Parallel random numbers: as easy as 1, 2, 3", SC'11), the generator of
// Random123 and cuRAND. Counter-based: the four words for (counter, key) are computed, never stored, so any
// element of any population draws its numbers independently and both backends draw the same ones.
#ifndef POPENGINE_KERNELS_PHILOX_H
#define POPENGINE_KERNELS_PHILOX_H
#include "common.h"
#include "lanes.h"

const uint PHILOX_M0 = 0xD2511F53u;
const uint PHILOX_M1 = 0xCD9E8D57u;
const uint PHILOX_W0 = 0x9E3779B9u;
const uint PHILOX_W1 = 0xBB67AE85u;

// A counter, or the four words it yields, for each lane.
struct PhiloxBlock {
    lane_uint x;
    lane_uint y;
    lane_uint z;
    lane_uint w;
};

KERNEL_FN PhiloxBlock philox_counter(lane_uint x, lane_uint y, lane_uint z, lane_uint w) {
    PhiloxBlock c;
    c.x = x;
    c.y = y;
    c.z = z;
    c.w = w;
    return c;
}

KERNEL_FN PhiloxBlock philox_round(PhiloxBlock c, uint key_x, uint key_y) {
    lane_uint hi0;
    lane_uint lo0;
    lane_uint hi1;
    lane_uint lo1;
    lane_mul_wide(PHILOX_M0, c.x, hi0, lo0);
    lane_mul_wide(PHILOX_M1, c.z, hi1, lo1);
    return philox_counter(hi1 ^ c.y ^ key_x, lo1, hi0 ^ c.w ^ key_y, lo0);
}

KERNEL_FN PhiloxBlock philox_block(PhiloxBlock c, uint key_x, uint key_y) {
    c = philox_round(c, key_x, key_y);
    for (int r = 1; r < 10; ++r) {
        key_x += PHILOX_W0;
        key_y += PHILOX_W1;
        c = philox_round(c, key_x, key_y);
    }
    return c;
}

// Word i (the same for every lane) of a block.
KERNEL_FN lane_uint philox_word(PhiloxBlock b, uint i) {
    return i == 0u ? b.x : (i == 1u ? b.y : (i == 2u ? b.z : b.w));
}

#ifndef KERNEL_LANES
KERNEL_FN uvec4 philox4x32_10(uvec4 ctr, uvec2 key) {
    PhiloxBlock b = philox_block(philox_counter(ctr.x, ctr.y, ctr.z, ctr.w), key.x, key.y);
    return uvec4(b.x, b.y, b.z, b.w);
}
#endif

// The top 24 bits as a float in [0, 1): exactly representable, so both backends agree bit for bit.
KERNEL_FN lane_float philox_unit_float(lane_uint word) {
    return lane_to_float(word >> 8u) * (1.0f / 16777216.0f);
}

// A uniform float in [-m, m): the GA's initial and mutated genes.
KERNEL_FN lane_float philox_symmetric(lane_uint word, lane_float m) {
    KERNEL_PRECISE lane_float value = (2.0f * philox_unit_float(word) - 1.0f) * m;
    return value;
}

#endif
