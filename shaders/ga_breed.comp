#version 450
// One generation's offspring of the populations in one chunk, fused: each invocation makes one child from its
// two parents (two-point crossover, uniform crossover or blending), mutates it and costs it. Children overwrite
// the slots of the dropped; parents are survivors, so no slot is both read and written.
#extension GL_GOOGLE_include_directive : require
#include "layout.h"
#include "cost.h"
#include "ga.h"

layout(local_size_x = 64) in;
layout(constant_id = 0) const uint TILE_WIDTH = 64u;
layout(constant_id = 1) const uint GENES = 150u;
layout(constant_id = 2) const uint TRANSFORMS = 6u;
layout(constant_id = 3) const uint COST_KIND = 0u;

layout(std430, binding = 0) buffer Genes { float genes[]; };
layout(std430, binding = 1) writeonly buffer Costs { float costs[]; };
layout(std430, binding = 2) readonly buffer Targets { float targets[]; };
layout(std430, binding = 3) readonly buffer TargetRowOf { uint target_row_of[]; };
// Per child: slot, father's slot, mother's slot (all relative to the chunk), index of the child in its population.
layout(std430, binding = 4) readonly buffer Children { uvec4 children[]; };
// Per population two uvec4: mating, blend rate bits (negative: drawn per gene), gene range bits, mutation table
// offset; then the population's random stream (its index across every process of an island model).
layout(std430, binding = 5) readonly buffer Settings { uvec4 settings[]; };
// Per setting, GENES thresholds: the mutation skip k is the number of entries <= a 31-bit word.
layout(std430, binding = 6) readonly buffer MutationSkips { uint mutation_skips[]; };
// Written by the host each generation; the first three words are the indirect dispatch's workgroup counts, so
// the recorded command buffer is submitted unchanged generation after generation.
layout(std430, binding = 7) readonly buffer Dispatch {
    uvec3 workgroups;
    uint child_count;
    uint generation;
} dispatch;

layout(push_constant) uniform Push {
    uint first_tile;
    uint tiles_per_population;
    uint key_low;
    uint key_high;
} push;

uint gene_at(uint slot, uint g) { return gene_index(slot / TILE_WIDTH, slot % TILE_WIDTH, g, GENES, TILE_WIDTH); }

// How many genes to pass over before the next mutated one: a binary search of the geometric distribution's
// cumulative thresholds, exact in integers so both backends mutate the same genes.
uint mutation_skip(uint table, uint word) {
    uint u = word >> 1u;
    uint low = 0u;
    uint high = GENES;
    while (low < high) {
        uint middle = (low + high) / 2u;
        if (mutation_skips[table + middle] <= u) low = middle + 1u;
        else high = middle;
    }
    return low;
}

void main() {
    uint index = gl_GlobalInvocationID.x;
    if (index >= dispatch.child_count) return;
    uvec4 child = children[index];
    uint population = (push.first_tile + child.x / TILE_WIDTH) / push.tiles_per_population;
    uvec4 setting = settings[2u * population];
    uint random_stream = settings[2u * population + 1u].x;
    uint mating = setting.x;
    float blend_rate = uintBitsToFloat(setting.y);
    float range = uintBitsToFloat(setting.z);
    bool sibling = (child.w & 1u) == 1u;
    uint father = sibling ? child.z : child.y;
    uint mother = sibling ? child.y : child.z;
    uvec2 key = uvec2(push.key_low, push.key_high);

    Stream pair = stream_begin(key, child.w >> 1u, random_stream, stream_tag(dispatch.generation, PURPOSE_PAIR_DRAWS));
    uint first_cut = 0u;
    uint second_cut = 0u;
    if (mating == MATING_TWO_POINT) {
        first_cut = stream_word(pair) % (GENES + 1u);
        pair = stream_advance(pair);
        second_cut = stream_word(pair) % (GENES + 1u);
        if (first_cut > second_cut) {
            uint swap = first_cut;
            first_cut = second_cut;
            second_cut = swap;
        }
    }
    Stream mutation = stream_begin(key, child.w, random_stream, stream_tag(dispatch.generation, PURPOSE_MUTATION));
    uint next_mutation = mutation_skip(setting.w, stream_word(mutation));
    mutation = stream_advance(mutation);

    uint row = target_row_of[population] * target_row_stride(GENES, TRANSFORMS);
    float pose[TRANSFORMS];
    for (uint t = 0u; t < TRANSFORMS; ++t) pose[t] = targets[row + t];
    float sum = 0.0;
    uint mask = 0u;
    for (uint g = 0u; g < GENES; g += TRANSFORMS) {
        for (uint t = 0u; t < TRANSFORMS; ++t) {
            uint i = g + t;
            float from_father = genes[gene_at(father, i)];
            float from_mother = genes[gene_at(mother, i)];
            float gene;
            if (mating == MATING_TWO_POINT) {
                gene = crossover_takes_other(i, first_cut, second_cut) ? from_mother : from_father;
            } else if (mating == MATING_UNIFORM) {
                if (i % 32u == 0u) {
                    mask = stream_word(pair);
                    pair = stream_advance(pair);
                }
                gene = ((mask >> (i % 32u)) & 1u) == 1u ? from_mother : from_father;
            } else {
                float b = blend_rate;
                if (b < 0.0) {
                    b = philox_unit_float(stream_word(pair));
                    pair = stream_advance(pair);
                }
                gene = blend(b, from_father, from_mother);
            }
            if (i == next_mutation) {
                gene = philox_symmetric(stream_word(mutation), range);
                mutation = stream_advance(mutation);
                next_mutation = i + 1u + mutation_skip(setting.w, stream_word(mutation));
                mutation = stream_advance(mutation);
            }
            genes[gene_at(child.x, i)] = gene;
            pose[t] += gene;
            sum += cost_term(COST_KIND, pose[t], targets[row + TRANSFORMS + g + t]);
        }
    }
    costs[child.x] = cost_finish(COST_KIND, sum, GENES);
}
