// kernels/ga_ops.h over GCC vector types: lane_float is 16 floats, so every kernel function runs 16 lanes per
// call. The source is the shaders' own; only the lane vocabulary (kernels/lanes.h) and the accessors differ.
#include "backends/cpu_ga_lanes.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>
#include <algorithm>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace pe::cpu_lanes {
namespace {

#define KERNEL_LANES 1
#define KERNEL_FN inline __attribute__((always_inline))

constexpr int kWidth = int(kCpuLanes);
typedef float lane_float __attribute__((vector_size(4 * kWidth)));
typedef std::uint32_t lane_uint __attribute__((vector_size(4 * kWidth)));
typedef std::int32_t lane_mask __attribute__((vector_size(4 * kWidth)));
static_assert(sizeof(lane_float) == kCpuLanes * sizeof(float));

KERNEL_FN lane_float lane_select(lane_mask m, lane_float a, lane_float b) { return m ? a : b; }
KERNEL_FN lane_uint lane_select(lane_mask m, lane_uint a, lane_uint b) { return m ? a : b; }
KERNEL_FN bool lane_any(lane_mask m) {
    std::uint64_t words[kWidth / 2];
    std::memcpy(words, &m, sizeof(m));
    std::uint64_t any = 0;
    for (std::uint64_t w : words) any |= w;
    return any != 0;
}
KERNEL_FN lane_float lanes_f(float x) { return lane_float{} + x; }
KERNEL_FN lane_uint lanes_u(std::uint32_t x) { return lane_uint{} + x; }
KERNEL_FN lane_float lane_to_float(lane_uint x) { return __builtin_convertvector(x, lane_float); }
KERNEL_FN lane_uint lane_to_uint(lane_float x) { return __builtin_convertvector(x, lane_uint); }
KERNEL_FN lane_uint lane_float_to_bits(lane_float x) { return (lane_uint)x; }
KERNEL_FN lane_float lane_bits_to_float(lane_uint x) { return (lane_float)x; }
KERNEL_FN lane_uint lane_min(lane_uint a, lane_uint b) { return a < b ? a : b; }
KERNEL_FN lane_uint lane_max(lane_uint a, lane_uint b) { return a < b ? b : a; }
KERNEL_FN lane_float lane_min(lane_float a, lane_float b) { return a < b ? a : b; }
KERNEL_FN lane_float lane_max(lane_float a, lane_float b) { return a < b ? b : a; }
// log2 of positive normal floats to about 1e-5: the exponent, plus ln(m) = 2 atanh((m - 1) / (m + 1)) for the
// mantissa m in [1, 2), its series cut after the t^7 term.
KERNEL_FN lane_float lane_log2(lane_float x) {
    const lane_uint bits = (lane_uint)x;
    const lane_float exponent = __builtin_convertvector((lane_mask)(bits >> 23) - 127, lane_float);
    const lane_float m = (lane_float)((bits & 0x007FFFFFu) | 0x3F800000u);
    const lane_float t = (m - 1.0f) / (m + 1.0f);
    const lane_float t2 = t * t;
    const lane_float ln_m = 2.0f * t * (1.0f + t2 * (1.0f / 3.0f + t2 * (1.0f / 5.0f + t2 * (1.0f / 7.0f))));
    return exponent + ln_m * 1.44269504f;
}
// Philox's multiplications: one 32 x 32 -> 64-bit multiply per pair of lanes, even and odd lanes apart.
KERNEL_FN void lane_mul_wide(std::uint32_t a, lane_uint b, lane_uint& high, lane_uint& low) {
#if defined(__AVX512F__)
    typedef std::uint64_t pairs __attribute__((vector_size(4 * kWidth)));
    const __m512i factor = (__m512i)(lane_uint{} + a);
    const pairs even = (pairs)_mm512_maskz_mul_epu32(0xFF, (__m512i)b, factor);
    const pairs odd = (pairs)_mm512_maskz_mul_epu32(0xFF, (__m512i)((pairs)b >> 32), factor);
    high = (lane_uint)_mm512_mask_blend_epi32(0xAAAA, (__m512i)(even >> 32), (__m512i)odd);
    low = (lane_uint)_mm512_mask_blend_epi32(0xAAAA, (__m512i)even, (__m512i)(odd << 32));
#else
    typedef std::uint64_t wide __attribute__((vector_size(8 * kWidth)));
    const wide product = __builtin_convertvector(b, wide) * a;
    high = __builtin_convertvector(product >> 32, lane_uint);
    low = __builtin_convertvector(product, lane_uint);
#endif
}
KERNEL_FN lane_float abs(lane_float x) {
    return (lane_float)((lane_uint)x & 0x7FFFFFFFu);
}
KERNEL_FN lane_float sqrt(lane_float x) {
    for (int l = 0; l < kWidth; ++l) x[l] = std::sqrt(x[l]);
    return x;
}

KERNEL_FN lane_float gather(const float* base, lane_uint index) {
#if defined(__AVX512F__)
    return (lane_float)_mm512_mask_i32gather_ps(_mm512_setzero_ps(), 0xFFFF, (__m512i)index, base, 4);
#else
    lane_float value;
    for (int l = 0; l < kWidth; ++l) value[l] = base[index[l]];
    return value;
#endif
}

KERNEL_FN lane_uint gather(const std::uint32_t* base, lane_uint index) {
#if defined(__AVX512F__)
    return (lane_uint)_mm512_mask_i32gather_epi32(_mm512_setzero_si512(), 0xFFFF, (__m512i)index, base, 4);
#else
    lane_uint value;
    for (int l = 0; l < kWidth; ++l) value[l] = base[index[l]];
    return value;
#endif
}

KERNEL_FN void scatter(float* base, lane_uint index, lane_float value, lane_mask mask) {
#if defined(__AVX512F__)
    _mm512_mask_i32scatter_ps(base, _mm512_movepi32_mask((__m512i)mask), (__m512i)index, (__m512)value, 4);
#else
    for (int l = 0; l < kWidth; ++l)
        if (mask[l]) base[index[l]] = value[l];
#endif
}

#include "../../kernels/common.h"
#include "../../kernels/lanes.h"

// What the accessors reach: the population, and a pair group's mutation overlays, lane-major ([child][gene][lane]).
struct LaneContext {
    const PopulationView& view;
    lane_uint* overlay;
};

KERNEL_FN void overlay_store(lane_uint* overlay, lane_uint gene, lane_uint bits, lane_mask mask) {
    std::uint32_t* words = reinterpret_cast<std::uint32_t*>(overlay);
    for (int l = 0; l < kWidth; ++l)
        if (mask[l]) words[gene[l] * kWidth + l] = bits[l];
}

#define GA_CONTEXT_PARAM const LaneContext &ctx,
#define GA_CONTEXT_ARG ctx,
#define GA_GENES ctx.view.genes_per_chromosome
#define GA_TRANSFORMS ctx.view.transforms
#define GA_COST_KIND ctx.view.cost_kind
#define GA_POSE_SIZE 64
#define GA_GENE(slot, g) gather(ctx.view.genes, (slot) * ctx.view.genes_per_chromosome + (g))
#define GA_STORE_GENE(slot, g, value, mask) \
    scatter(ctx.view.genes, (slot) * ctx.view.genes_per_chromosome + (g), value, mask)
#define GA_TARGET(i) ctx.view.targets_row[i]
#define GA_MUTATION_THRESHOLD(i) gather(ctx.view.thresholds, i)
#define GA_OVERLAY_CLEAR(child) \
    std::fill_n(ctx.overlay + std::size_t(child) * GA_GENES, GA_GENES, lanes_u(GA_NOT_MUTATED))
#define GA_OVERLAY_STORE(child, g, bits, mask) overlay_store(ctx.overlay + std::size_t(child) * GA_GENES, g, bits, mask)
#define GA_OVERLAY_LOAD(child, g) ctx.overlay[std::size_t(child) * GA_GENES + (g)]
#include "../../kernels/ga_ops.h"

GaUniforms uniforms_of(const PopulationDraws& draws) {
    GaUniforms u;
    u.mating = draws.mating;
    u.blend_rate = draws.blend_rate;
    u.gene_range = draws.gene_range;
    u.random_stream = draws.random_stream;
    u.skip_scale = draws.skip_scale;
    u.key_x = std::uint32_t(draws.seed);
    u.key_y = std::uint32_t(draws.seed >> 32);
    u.generation = draws.generation;
    return u;
}

// Lanes past `count` repeat lane 0's inputs and write nothing.
lane_mask lanes_below(std::uint32_t count) {
    lane_mask mask;
    for (int l = 0; l < kWidth; ++l) mask[l] = std::uint32_t(l) < count ? -1 : 0;
    return mask;
}

}  // namespace

void breed_pairs(const PopulationView& view, const PopulationDraws& draws, const BredPair* pairs, std::uint32_t count,
                 float* costs) {
    GaPair lanes;
    const lane_mask active = lanes_below(count);
    for (int l = 0; l < kWidth; ++l) {
        const BredPair& pair = pairs[std::uint32_t(l) < count ? l : 0];
        lanes.father[l] = pair.father;
        lanes.mother[l] = pair.mother;
        lanes.first_child[l] = pair.first_child;
        lanes.second_child[l] = pair.second_child;
        lanes.index[l] = pair.index;
        lanes.write_first[l] = pair.write_first ? -1 : 0;
        lanes.write_second[l] = pair.write_second ? -1 : 0;
    }
    lanes.write_first &= active;
    lanes.write_second &= active;
    lane_float first_cost;
    lane_float second_cost;
    thread_local std::vector<lane_uint> overlay;
    overlay.resize(2 * std::size_t(view.genes_per_chromosome));
    ga_breed_pair(LaneContext{view, overlay.data()}, uniforms_of(draws), lanes, first_cost, second_cost);
    for (std::uint32_t l = 0; l < count; ++l) {
        costs[2 * l] = first_cost[l];
        costs[2 * l + 1] = second_cost[l];
    }
}

void prefetch_parents(const PopulationView& view, const BredPair* pairs, std::uint32_t count) {
    const std::size_t row_bytes = std::size_t(view.genes_per_chromosome) * sizeof(float);
    for (std::uint32_t i = 0; i < count; ++i) {
        for (std::uint32_t parent : {pairs[i].father, pairs[i].mother}) {
            const char* row = reinterpret_cast<const char*>(view.genes + std::size_t(parent) * view.genes_per_chromosome);
            for (std::size_t offset = 0; offset < row_bytes; offset += 64) __builtin_prefetch(row + offset);
        }
    }
}

void initial_candidates(const PopulationView& view, const PopulationDraws& draws, const std::uint32_t* candidates,
                        const std::uint32_t* slots, std::uint32_t count, bool store, float* costs) {
    lane_uint candidate;
    lane_uint slot;
    for (int l = 0; l < kWidth; ++l) {
        const std::uint32_t from = std::uint32_t(l) < count ? l : 0;
        candidate[l] = candidates[from];
        slot[l] = slots[from];
    }
    const lane_mask writes = store ? lanes_below(count) : lanes_below(0);
    const lane_float cost = ga_initial_candidate(LaneContext{view, nullptr}, uniforms_of(draws), candidate, slot, writes);
    for (std::uint32_t l = 0; l < count; ++l) costs[l] = cost[l];
}

void chromosome_costs(const PopulationView& view, std::uint32_t first, std::uint32_t count, float* costs) {
    lane_uint slot;
    for (int l = 0; l < kWidth; ++l) slot[l] = first + (std::uint32_t(l) < count ? l : 0);
    const lane_float cost = ga_chromosome_cost(LaneContext{view, nullptr}, slot);
    for (std::uint32_t l = 0; l < count; ++l) costs[l] = cost[l];
}

}  // namespace pe::cpu_lanes
