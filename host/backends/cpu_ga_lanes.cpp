// kernels/ga_ops.h over GCC vector types: lane_float is 16 floats, so every kernel function runs 16 lanes per
// call. The source is the shaders' own; only the lane vocabulary (kernels/lanes.h) and the accessors differ.
#include "backends/cpu_ga_lanes.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>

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
KERNEL_FN lane_uint lane_min(lane_uint a, lane_uint b) { return a < b ? a : b; }
KERNEL_FN lane_uint lane_max(lane_uint a, lane_uint b) { return a < b ? b : a; }
KERNEL_FN lane_uint mul_hi(std::uint32_t a, lane_uint b) {
    typedef std::uint64_t wide __attribute__((vector_size(8 * kWidth)));
    return __builtin_convertvector((__builtin_convertvector(b, wide) * a) >> 32, lane_uint);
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

#define GA_CONTEXT_PARAM const PopulationView &view,
#define GA_CONTEXT_ARG view,
#define GA_GENES view.genes_per_chromosome
#define GA_TRANSFORMS view.transforms
#define GA_COST_KIND view.cost_kind
#define GA_POSE_SIZE 64
#define GA_GENE(slot, g) gather(view.genes, (slot) * view.genes_per_chromosome + (g))
#define GA_STORE_GENE(slot, g, value, mask) scatter(view.genes, (slot) * view.genes_per_chromosome + (g), value, mask)
#define GA_TARGET(i) view.targets_row[i]
#define GA_MUTATION_THRESHOLD(i) gather(view.thresholds, i)
#include "../../kernels/ga_ops.h"

GaUniforms uniforms_of(const PopulationDraws& draws) {
    GaUniforms u;
    u.mating = draws.mating;
    u.blend_rate = draws.blend_rate;
    u.gene_range = draws.gene_range;
    u.random_stream = draws.random_stream;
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
    ga_breed_pair(view, uniforms_of(draws), lanes, first_cost, second_cost);
    for (std::uint32_t l = 0; l < count; ++l) {
        costs[2 * l] = first_cost[l];
        costs[2 * l + 1] = second_cost[l];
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
    const lane_float cost = ga_initial_candidate(view, uniforms_of(draws), candidate, slot, writes);
    for (std::uint32_t l = 0; l < count; ++l) costs[l] = cost[l];
}

void chromosome_costs(const PopulationView& view, std::uint32_t first, std::uint32_t count, float* costs) {
    lane_uint slot;
    for (int l = 0; l < kWidth; ++l) slot[l] = first + (std::uint32_t(l) < count ? l : 0);
    const lane_float cost = ga_chromosome_cost(view, slot);
    for (std::uint32_t l = 0; l < count; ++l) costs[l] = cost[l];
}

}  // namespace pe::cpu_lanes
