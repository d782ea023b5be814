// kernels/ga_ops.h over GCC vector types: lane_float is 16 floats, so every kernel function runs 16 lanes per
// call. The source is the shaders' own; only the lane vocabulary (kernels/lanes.h) and the accessors differ.
// Compiled once per problem and instruction set (cmake/popengine_problem.cmake), named by POPENGINE_PROBLEM and
// POPENGINE_LANE_ISA; the problem's kernel is the popengine_problem.h on the include path.
#include "backends/cpu_ga_lanes.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>
#include <algorithm>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace pe::cpu_lanes::POPENGINE_PROBLEM::POPENGINE_LANE_ISA {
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
#if defined(__AVX512F__)
    return _mm512_test_epi32_mask((__m512i)m, (__m512i)m) != 0;
#else
    std::uint64_t words[kWidth / 2];
    std::memcpy(words, &m, sizeof(m));
    std::uint64_t any = 0;
    for (std::uint64_t w : words) any |= w;
    return any != 0;
#endif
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
KERNEL_FN lane_float lane_floor(lane_float x) {
    for (int l = 0; l < kWidth; ++l) x[l] = std::floor(x[l]);
    return x;
}

#include "common.h"
#include "lanes.h"

// A group's chromosomes staged lane-major: gene g of tile column c at tile[g * kTileColumns + c]. The kernels see
// tile columns as slots, and this build names them lane-consecutively (a pair group's fathers in columns 0-15,
// mothers in 16-31; its first children in 0-15 and second children in 16-31 of the child tile), so a gene of 16
// lanes is one vector load or store; rows move in and out of tiles by 16 x 16 in-register transposes.
constexpr std::uint32_t kTileColumns = 2 * kCpuLanes;

// The view is a copy: the tiles are written through memcpy, which may alias anything a reference reaches, so
// the gene loop would reload its fields at every gene.
struct LaneContext {
    PopulationView view;
    const float* parents;   // tile
    float* children;        // tile
};

KERNEL_FN lane_float tile_load(const float* tile, std::uint32_t g, lane_uint columns) {
    lane_float value;
    std::memcpy(&value, tile + std::size_t(g) * kTileColumns + columns[0], sizeof(value));
    return value;
}

KERNEL_FN void tile_store(float* tile, std::uint32_t g, lane_uint columns, lane_float value) {
    std::memcpy(tile + std::size_t(g) * kTileColumns + columns[0], &value, sizeof(value));
}

#define GA_CONTEXT_PARAM const LaneContext &ctx,
#define GA_CONTEXT_ARG ctx,
#define GA_GENES ctx.view.genes_per_chromosome
#define GA_TRANSFORMS ctx.view.transforms
#define GA_COST_KIND ctx.view.cost_kind
#define GA_POSE_SIZE 64
#define GA_GENE(slot, g) tile_load(ctx.parents, g, slot)
// Every lane stores into the tile; stage_out writes only the rows whose lanes are masked in.
#define GA_STORE_GENE(slot, g, value, mask) (static_cast<void>(mask), tile_store(ctx.children, g, slot, value))
#define PROBLEM_DATA(i) ctx.view.data_row[i]
#define GA_MUTATION_THRESHOLD ctx.view.mutation_threshold
#define GA_GENE_RANGE(t) lanes_f(ctx.view.gene_ranges[t])
#include "ga_ops.h"

GaUniforms uniforms_of(const PopulationDraws& draws) {
    GaUniforms u;
    u.mating = draws.mating;
    u.blend_rate = draws.blend_rate;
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

lane_uint columns_from(std::uint32_t first) {
    lane_uint columns;
    for (int l = 0; l < kWidth; ++l) columns[l] = first + std::uint32_t(l);
    return columns;
}

// One stage of the 16 x 16 transpose: rows i and i + b (bit b of i clear) swap the b x b blocks off the diagonal
// of their 2b x 2b block. KEEP and TAKE index the pair (rows[i], rows[i + b]) as __builtin_shufflevector does
// (GCC and Clang): the new rows i and i + b.
#define POPENGINE_INDICES(...) __VA_ARGS__
#define POPENGINE_BUTTERFLY(b, KEEP, TAKE)                                         \
    for (int i = 0; i < kWidth; ++i) {                                             \
        if (i & (b)) continue;                                                     \
        const lane_float top = rows[i];                                            \
        const lane_float bottom = rows[i + (b)];                                   \
        rows[i] = __builtin_shufflevector(top, bottom, POPENGINE_INDICES KEEP);    \
        rows[i + (b)] = __builtin_shufflevector(top, bottom, POPENGINE_INDICES TAKE); \
    }

KERNEL_FN void transpose(lane_float (&rows)[kWidth]) {
    static_assert(kWidth == 16);
    POPENGINE_BUTTERFLY(8, (0, 1, 2, 3, 4, 5, 6, 7, 16, 17, 18, 19, 20, 21, 22, 23),
                        (8, 9, 10, 11, 12, 13, 14, 15, 24, 25, 26, 27, 28, 29, 30, 31))
    POPENGINE_BUTTERFLY(4, (0, 1, 2, 3, 16, 17, 18, 19, 8, 9, 10, 11, 24, 25, 26, 27),
                        (4, 5, 6, 7, 20, 21, 22, 23, 12, 13, 14, 15, 28, 29, 30, 31))
    POPENGINE_BUTTERFLY(2, (0, 1, 16, 17, 4, 5, 20, 21, 8, 9, 24, 25, 12, 13, 28, 29),
                        (2, 3, 18, 19, 6, 7, 22, 23, 10, 11, 26, 27, 14, 15, 30, 31))
    POPENGINE_BUTTERFLY(1, (0, 16, 2, 18, 4, 20, 6, 22, 8, 24, 10, 26, 12, 28, 14, 30),
                        (1, 17, 3, 19, 5, 21, 7, 23, 9, 25, 11, 27, 13, 29, 15, 31))
}
#undef POPENGINE_BUTTERFLY
#undef POPENGINE_INDICES

// The first `count` <= 16 floats of a row, the rest zero. AVX-512 moves exactly those under a mask, where a
// memcpy of a run-time length is a library call per row of a chromosome's last, partial block.
KERNEL_FN void load_prefix(lane_float& target, const float* source, std::uint32_t count) {
#if defined(__AVX512F__)
    target = (lane_float)_mm512_maskz_loadu_ps(__mmask16((1u << count) - 1u), source);
#else
    target = lane_float{};
    std::memcpy(&target, source, count * sizeof(float));
#endif
}

KERNEL_FN void store_prefix(float* target, const lane_float& value, std::uint32_t count) {
#if defined(__AVX512F__)
    _mm512_mask_storeu_ps(target, __mmask16((1u << count) - 1u), (__m512)value);
#else
    std::memcpy(target, &value, count * sizeof(float));
#endif
}

// Genes [first, first + count) of rows[r] (r < 16, count <= 16) into tile columns `column` + r. A whole block
// (count = 16, the compile-time case) stays in registers; a chromosome's last, partial one goes through memory.
KERNEL_FN void stage_in_block(const float* const* rows, std::uint32_t first, std::uint32_t count, float* tile,
                              std::uint32_t column) {
    lane_float block[kWidth];
    for (int r = 0; r < kWidth; ++r) load_prefix(block[r], rows[r] + first, count);
    transpose(block);
    for (std::uint32_t j = 0; j < count; ++j) {
        std::memcpy(tile + std::size_t(first + j) * kTileColumns + column, &block[j], sizeof(lane_float));
    }
}

// Tile columns `column` + r, genes [first, first + count), back to rows[r] where rows[r] is not null.
KERNEL_FN void stage_out_block(const float* tile, std::uint32_t column, std::uint32_t first, std::uint32_t count,
                               float* const* rows) {
    lane_float block[kWidth];
    for (std::uint32_t j = 0; j < kCpuLanes; ++j) {
        block[j] = lane_float{};
        if (j < count) std::memcpy(&block[j], tile + std::size_t(first + j) * kTileColumns + column, sizeof(lane_float));
    }
    transpose(block);
    for (int r = 0; r < kWidth; ++r) {
        if (rows[r]) store_prefix(rows[r] + first, block[r], count);
    }
}

// Chromosome rows[r] (r < 16) into tile column `column` + r.
void stage_in(const float* const* rows, std::uint32_t genes, float* tile, std::uint32_t column) {
    std::uint32_t first = 0;
    for (; first + kCpuLanes <= genes; first += kCpuLanes) stage_in_block(rows, first, kCpuLanes, tile, column);
    if (first < genes) stage_in_block(rows, first, genes - first, tile, column);
}

// Tile column `column` + r back to chromosome rows[r], where rows[r] is not null.
void stage_out(const float* tile, std::uint32_t column, std::uint32_t genes, float* const* rows) {
    std::uint32_t first = 0;
    for (; first + kCpuLanes <= genes; first += kCpuLanes) stage_out_block(tile, column, first, kCpuLanes, rows);
    if (first < genes) stage_out_block(tile, column, first, genes - first, rows);
}

// Tiles for one group, kept per thread: a row per gene.
float* tile(std::vector<float>& storage, std::uint32_t genes) {
    storage.resize(std::size_t(genes) * kTileColumns);
    return storage.data();
}

float* row_of(const PopulationView& view, std::uint32_t chromosome) {
    return view.genes + std::size_t(chromosome) * view.genes_per_chromosome;
}

}  // namespace

void breed_pairs(const PopulationView& view, const PopulationDraws& draws, const BredPair* pairs, std::uint32_t count,
                 float* costs) {
    thread_local std::vector<float> parent_storage;
    thread_local std::vector<float> child_storage;
    const std::uint32_t genes = view.genes_per_chromosome;
    const LaneContext ctx{view, tile(parent_storage, genes), tile(child_storage, genes)};
    const float* fathers[kCpuLanes];
    const float* mothers[kCpuLanes];
    float* first_children[kCpuLanes];
    float* second_children[kCpuLanes];
    GaPair lanes;
    for (std::uint32_t l = 0; l < kCpuLanes; ++l) {
        const bool active = l < count;
        const BredPair& pair = pairs[active ? l : 0];
        fathers[l] = row_of(view, pair.father);
        mothers[l] = row_of(view, pair.mother);
        first_children[l] = active && pair.write_first ? row_of(view, pair.first_child) : nullptr;
        second_children[l] = active && pair.write_second ? row_of(view, pair.second_child) : nullptr;
        lanes.index[l] = pair.index;
        lanes.write_first[l] = first_children[l] ? -1 : 0;
        lanes.write_second[l] = second_children[l] ? -1 : 0;
    }
    stage_in(fathers, genes, const_cast<float*>(ctx.parents), 0);
    stage_in(mothers, genes, const_cast<float*>(ctx.parents), kCpuLanes);
    lanes.father = lanes.first_child = columns_from(0);
    lanes.mother = lanes.second_child = columns_from(kCpuLanes);
    lane_float first_cost;
    lane_float second_cost;
    ga_breed_pair(ctx, uniforms_of(draws), lanes, first_cost, second_cost);
    stage_out(ctx.children, 0, genes, first_children);
    stage_out(ctx.children, kCpuLanes, genes, second_children);
    for (std::uint32_t l = 0; l < count; ++l) {
        costs[2 * l] = first_cost[l];
        costs[2 * l + 1] = second_cost[l];
    }
}

void prefetch_rows(const PopulationView& view, const BredPair* pairs, std::uint32_t count) {
    const std::size_t row_bytes = std::size_t(view.genes_per_chromosome) * sizeof(float);
    for (std::uint32_t i = 0; i < count; ++i) {
        const char* father = reinterpret_cast<const char*>(row_of(view, pairs[i].father));
        const char* mother = reinterpret_cast<const char*>(row_of(view, pairs[i].mother));
        const char* first = reinterpret_cast<const char*>(row_of(view, pairs[i].first_child));
        const char* second = reinterpret_cast<const char*>(row_of(view, pairs[i].second_child));
        for (std::size_t offset = 0; offset < row_bytes; offset += 64) {
            __builtin_prefetch(father + offset, 0);
            __builtin_prefetch(mother + offset, 0);
            __builtin_prefetch(first + offset, 1);
            __builtin_prefetch(second + offset, 1);
        }
    }
}

void initial_candidates(const PopulationView& view, const PopulationDraws& draws, const std::uint32_t* candidates,
                        const std::uint32_t* slots, std::uint32_t count, bool store, float* costs) {
    thread_local std::vector<float> child_storage;
    const LaneContext ctx{view, nullptr, tile(child_storage, view.genes_per_chromosome)};
    lane_uint candidate;
    float* rows[kCpuLanes];
    for (std::uint32_t l = 0; l < kCpuLanes; ++l) {
        candidate[l] = candidates[l < count ? l : 0];
        rows[l] = store && l < count ? row_of(view, slots[l]) : nullptr;
    }
    const lane_float cost = ga_initial_candidate(ctx, uniforms_of(draws), candidate, columns_from(0), lanes_below(count));
    if (store) stage_out(ctx.children, 0, view.genes_per_chromosome, rows);
    for (std::uint32_t l = 0; l < count; ++l) costs[l] = cost[l];
}

void chromosome_costs(const PopulationView& view, std::uint32_t first, std::uint32_t count, float* costs) {
    thread_local std::vector<float> parent_storage;
    const LaneContext ctx{view, tile(parent_storage, view.genes_per_chromosome), nullptr};
    const float* rows[kCpuLanes];
    for (std::uint32_t l = 0; l < kCpuLanes; ++l) rows[l] = row_of(view, first + (l < count ? l : 0));
    stage_in(rows, view.genes_per_chromosome, const_cast<float*>(ctx.parents), 0);
    const lane_float cost = ga_chromosome_cost(ctx, columns_from(0));
    for (std::uint32_t l = 0; l < count; ++l) costs[l] = cost[l];
}

extern const LaneKernels kernels{POPENGINE_LANE_ISA_NAME, breed_pairs, prefetch_rows, initial_candidates, chromosome_costs};

// ProblemKernels::data_length, evaluated here, where the problem's kernel is C++.
std::uint32_t data_length(std::uint32_t genes, std::uint32_t transforms) {
#ifdef PROBLEM_DATA_LENGTH
    return PROBLEM_DATA_LENGTH(genes, transforms);
#else
    return static_cast<void>(genes), static_cast<void>(transforms), 0;
#endif
}

}  // namespace pe::cpu_lanes::POPENGINE_PROBLEM::POPENGINE_LANE_ISA
