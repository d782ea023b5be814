#version 450
// The initial population, generated from counters and never stored beyond what is kept (kernels/ga_ops.h).
// Score mode (WRITE = 0) costs candidate round*N + c for every slot c; write mode (WRITE = 1) regenerates the
// candidate the host chose for each slot, writes its genes and its cost.
#extension GL_GOOGLE_include_directive : require
#include "dispatch.h"
#include "layout.h"
#include "ga.h"

layout(local_size_x = SLOT_WORKGROUP_SIZE) in;
layout(constant_id = 0) const uint TILE_WIDTH = 64u;
layout(constant_id = 1) const uint GENES = 150u;
layout(constant_id = 2) const uint TRANSFORMS = 6u;
layout(constant_id = 3) const uint COST_KIND = 0u;
layout(constant_id = 4) const uint WRITE = 0u;
layout(constant_id = 5) const uint ROW_FLOATS = 156u;    // floats per data row

layout(std430, binding = 0) buffer Genes { float genes[]; };
layout(std430, binding = 1) writeonly buffer Costs { float costs[]; };
layout(std430, binding = 2) readonly buffer Targets { float targets[]; };
layout(std430, binding = 3) readonly buffer TargetRowOf { uint target_row_of[]; };
layout(std430, binding = 4) readonly buffer Chosen { uint chosen[]; };          // write mode: candidate per slot
// Per population two uvec4: [2p].z = its gene range table's offset, [2p + 1].x = its random stream.
layout(std430, binding = 5) readonly buffer Settings { uvec4 settings[]; };
// Per setting, TRANSFORMS gene ranges m_t.
layout(std430, binding = 6) readonly buffer GeneRanges { float gene_ranges[]; };

layout(push_constant) uniform Push { GaInitPush push; };

uint target_row;
uint range_table;

#define GA_GENES GENES
#define GA_TRANSFORMS TRANSFORMS
#define GA_COST_KIND COST_KIND
#define GA_POSE_SIZE TRANSFORMS
#define GA_GENE(slot, g) genes[gene_index((slot) / TILE_WIDTH, (slot) % TILE_WIDTH, g, GENES, TILE_WIDTH)]
#define GA_STORE_GENE(slot, g, value, mask) if (mask) GA_GENE(slot, g) = value
#define PROBLEM_DATA(i) targets[target_row + (i)]
#define GA_MUTATION_THRESHOLD 0u
#define GA_GENE_RANGE(t) gene_ranges[range_table + (t)]
#define GA_CONTEXT_PARAM
#define GA_CONTEXT_ARG
#include "ga_ops.h"

void main() {
    uint slot = gl_GlobalInvocationID.x;
    uint tile = slot / TILE_WIDTH;
    uint global_tile = push.first_tile + tile;
    uint population = global_tile / push.tiles_per_population;
    uint chromosome = (global_tile % push.tiles_per_population) * TILE_WIDTH + slot % TILE_WIDTH;
    if (tile >= push.tiles || chromosome >= push.chromosomes) return;
    GaUniforms u;
    range_table = settings[2u * population].z;
    u.random_stream = settings[2u * population + 1u].x;
    u.key_x = push.key_low;
    u.key_y = push.key_high;
    target_row = target_row_of[population] * ROW_FLOATS;
    uint candidate = WRITE == 1u ? chosen[slot] : push.round * push.chromosomes + chromosome;
    costs[slot] = ga_initial_candidate(u, candidate, slot, WRITE == 1u);
}
