#version 450
// One generation's offspring whose first children lie in one chunk: each invocation breeds one pair's two children
// with kernels/ga_ops.h (mated, mutated, costed in one pass). Children overwrite the slots of the dropped;
// parents are survivors, so no slot is both read and written. Genes and costs are reached through their
// buffers' addresses: a population may span several chunks (it may exceed one storage binding), and a pair's
// parents and children lie anywhere in it.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_buffer_reference : require
#extension GL_EXT_buffer_reference_uvec2 : require
#include "dispatch.h"
#include "layout.h"
#include "ga.h"

layout(local_size_x_id = 5) in;                   // pairs to a workgroup: the host's breed_workgroup_for
layout(constant_id = 0) const uint TILE_WIDTH = 64u;
layout(constant_id = 1) const uint GENES = 150u;
layout(constant_id = 2) const uint TRANSFORMS = 6u;
layout(constant_id = 3) const uint COST_KIND = 0u;
layout(constant_id = 4) const uint ROW_FLOATS = 156u;    // floats per data row

layout(buffer_reference, std430, buffer_reference_align = 4) buffer Floats { float values[]; };
layout(std430, binding = 0) readonly buffer Targets { float targets[]; };
layout(std430, binding = 1) readonly buffer TargetRowOf { uint target_row_of[]; };
// Per pair two uvec4: the first and second child's slots, the father's and the mother's (all relative to the
// segment, the buffer that holds the population); then the pair's index in its population and which children
// to write (bit 0 first, bit 1 second).
layout(std430, binding = 2) readonly buffer Pairs { uvec4 pairs[]; };
// Per population two uvec4: mating, blend rate bits (negative: drawn per gene), gene range table offset,
// mutation threshold (host/backend.hpp mutation_threshold); then the population's random stream (its index across
// every process of an island model).
layout(std430, binding = 3) readonly buffer Settings { uvec4 settings[]; };
// Written by the host each generation (kernels/dispatch.h).
layout(std430, binding = 4) readonly buffer Dispatch { GaBreedDispatch dispatch; };
// Per setting, TRANSFORMS gene ranges m_t.
layout(std430, binding = 5) readonly buffer GeneRanges { float gene_ranges[]; };

layout(push_constant) uniform Push { GaBreedPush push; };

uint target_row;       // the first float of the population's data row
uint mutation_threshold;
uint range_table;      // the offset of its gene ranges

uint gene_at(uint slot, uint g) { return gene_index(slot / TILE_WIDTH, slot % TILE_WIDTH, g, GENES, TILE_WIDTH); }

#define GA_GENES GENES
#define GA_TRANSFORMS TRANSFORMS
#define GA_COST_KIND COST_KIND
#define GA_POSE_SIZE TRANSFORMS
#define GA_GENE(slot, g) Floats(push.genes).values[gene_at(slot, g)]
#define GA_STORE_GENE(slot, g, value, mask) if (mask) Floats(push.genes).values[gene_at(slot, g)] = value
#define PROBLEM_DATA(i) targets[target_row + (i)]
#define GA_MUTATION_THRESHOLD mutation_threshold
#define GA_GENE_RANGE(t) gene_ranges[range_table + (t)]
#define GA_CONTEXT_PARAM
#define GA_CONTEXT_ARG
#include "ga_ops.h"

void main() {
    if (gl_GlobalInvocationID.x >= dispatch.pair_count) return;
    uint index = dispatch.first_pair + gl_GlobalInvocationID.x;
    uvec4 slots = pairs[2u * index];
    uvec4 about = pairs[2u * index + 1u];
    GaPair pair;
    pair.first_child = slots.x;
    pair.second_child = slots.y;
    pair.father = slots.z;
    pair.mother = slots.w;
    pair.index = about.x;
    pair.write_first = (about.y & 1u) != 0u;
    pair.write_second = (about.y & 2u) != 0u;

    uint population = (push.first_tile + pair.father / TILE_WIDTH) / push.tiles_per_population;
    uvec4 setting = settings[2u * population];
    GaUniforms u;
    u.mating = setting.x;
    u.blend_rate = uintBitsToFloat(setting.y);
    range_table = setting.z;
    u.random_stream = settings[2u * population + 1u].x;
    u.key_x = push.key_low;
    u.key_y = push.key_high;
    u.generation = dispatch.generation;
    target_row = target_row_of[population] * ROW_FLOATS;
    mutation_threshold = setting.w;

    float first_cost;
    float second_cost;
    ga_breed_pair(u, pair, first_cost, second_cost);
    if (pair.write_first) Floats(push.costs).values[pair.first_child] = first_cost;
    if (pair.write_second) Floats(push.costs).values[pair.second_child] = second_cost;
}
