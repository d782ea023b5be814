#version 450
// Cost of every chromosome of a run of the bound tiles (kernels/ga_ops.h): one invocation per slot.
#extension GL_GOOGLE_include_directive : require
#include "dispatch.h"
#include "layout.h"
#include "ga.h"

layout(local_size_x = SLOT_WORKGROUP_SIZE) in;
layout(constant_id = 0) const uint TILE_WIDTH = 64u;
layout(constant_id = 1) const uint GENES = 150u;
layout(constant_id = 2) const uint TRANSFORMS = 6u;
layout(constant_id = 3) const uint COST_KIND = 0u;
layout(constant_id = 4) const uint ROW_FLOATS = 156u;    // floats per data row

layout(std430, binding = 0) readonly buffer Genes { float genes[]; };
layout(std430, binding = 1) writeonly buffer Costs { float costs[]; };
layout(std430, binding = 2) readonly buffer Targets { float targets[]; };
layout(std430, binding = 3) readonly buffer TargetRowOf { uint target_row_of[]; };

layout(push_constant) uniform Push { CostPush push; };

uint target_row;

#define GA_GENES GENES
#define GA_TRANSFORMS TRANSFORMS
#define GA_COST_KIND COST_KIND
#define GA_POSE_SIZE TRANSFORMS
#define GA_GENE(slot, g) genes[gene_index((slot) / TILE_WIDTH, (slot) % TILE_WIDTH, g, GENES, TILE_WIDTH)]
#define GA_STORE_GENE(slot, g, value, mask)
#define PROBLEM_DATA(i) targets[target_row + (i)]
#define GA_MUTATION_THRESHOLD 0u
#define GA_GENE_RANGE(t) 0.0f
#define GA_CONTEXT_PARAM
#define GA_CONTEXT_ARG
#include "ga_ops.h"

void main() {
    uint slot = push.begin_tile * TILE_WIDTH + gl_GlobalInvocationID.x;
    uint tile = slot / TILE_WIDTH;
    uint global_tile = push.first_tile + tile;
    uint population = global_tile / push.tiles_per_population;
    uint chromosome = (global_tile % push.tiles_per_population) * TILE_WIDTH + slot % TILE_WIDTH;
    if (tile >= push.end_tile || chromosome >= push.chromosomes) return;
    target_row = target_row_of[population] * ROW_FLOATS;
    costs[slot] = ga_chromosome_cost(slot);
}
