// The GA's per-gene math: random streams, mating and mutation. Each random draw is a Philox word addressed by
// (seed; block, index, population, generation and purpose), so a child's genes are the same on every backend
// and can be recomputed anywhere.
#ifndef POPENGINE_KERNELS_GA_H
#define POPENGINE_KERNELS_GA_H
#include "common.h"
#include "lanes.h"
#include "philox.h"

// The fourth counter word: generation << 2 | purpose (generation 0 is the initial population).
const uint PURPOSE_INITIAL_GENES = 0u;
const uint PURPOSE_PAIR_DRAWS = 1u;   // crossover points and uniform-crossover masks of a pair
const uint PURPOSE_GENE_DRAWS = 2u;   // the state of a pair's gene stream: blend factors, mutations
const uint PURPOSE_PAIRING = 3u;      // the host's parent choices

const uint MATING_TWO_POINT = 0u;
const uint MATING_UNIFORM = 1u;
const uint MATING_BLEND = 2u;

KERNEL_FN uint stream_tag(uint generation, uint purpose) { return (generation << 2u) | purpose; }

KERNEL_FN lane_uint xoshiro_rotl(lane_uint x, uint k) { return (x << k) | (x >> (32u - k)); }

// The next word of xoshiro128** from state (x, y, z, w) = (s0, s1, s2, s3), which it advances. The
// multiplications by 5 and 9 are written as shifts and adds, which SIMD builds have at full width.
KERNEL_FN lane_uint xoshiro_next(KERNEL_INOUT(PhiloxBlock) s) {
    lane_uint rotated = xoshiro_rotl(s.y + (s.y << 2u), 7u);
    lane_uint result = rotated + (rotated << 3u);
    lane_uint shifted = s.y << 9u;
    s.z = s.z ^ s.x;
    s.w = s.w ^ s.y;
    s.y = s.y ^ s.z;
    s.x = s.x ^ s.w;
    s.z = s.z ^ shifted;
    s.w = xoshiro_rotl(s.w, 11u);
    return result;
}

#ifndef KERNEL_LANES
// Consecutive words of one Philox counter sequence, block after block, four words each: the host's draws.
struct Stream {
    uvec4 counter;
    uvec2 key;
    uvec4 words;
    uint next;
};

KERNEL_FN Stream stream_begin(uvec2 key, uint index, uint population, uint tag) {
    Stream s;
    s.counter = uvec4(0u, index, population, tag);
    s.key = key;
    s.words = philox4x32_10(s.counter, key);
    s.next = 0u;
    return s;
}

KERNEL_FN uint stream_word(Stream s) { return s.words[s.next]; }

KERNEL_FN Stream stream_advance(Stream s) {
    s.next += 1u;
    if (s.next == 4u) {
        s.counter.x += 1u;
        s.words = philox4x32_10(s.counter, s.key);
        s.next = 0u;
    }
    return s;
}
#endif

// Two-point crossover: the genes in [first, second) come from the other parent.
KERNEL_FN bool crossover_takes_other(uint g, uint first_cut, uint second_cut) { return g >= first_cut && g < second_cut; }

// The paper's Eq. 3: child = b * father + (1 - b) * mother; the sibling takes the parents the other way round.
KERNEL_FN lane_float blend(lane_float b, lane_float father, lane_float mother) {
    KERNEL_PRECISE lane_float child = b * father + (1.0f - b) * mother;
    return child;
}

#endif
