#version 450
// Cost of every chromosome of a run of tiles: one invocation per chromosome, a workgroup per tile.
#extension GL_GOOGLE_include_directive : require
#include "layout.h"
#include "cost.h"

layout(local_size_x_id = 0) in;                 // tile width: chromosomes per tile
layout(constant_id = 1) const uint GENES = 150u;
layout(constant_id = 2) const uint TRANSFORMS = 6u;
layout(constant_id = 3) const uint COST_KIND = 0u;

layout(std430, binding = 0) readonly buffer Genes { float genes[]; };
layout(std430, binding = 1) writeonly buffer Costs { float costs[]; };
layout(std430, binding = 2) readonly buffer Targets { float targets[]; };
layout(std430, binding = 3) readonly buffer TargetRowOf { uint target_row_of[]; };

layout(push_constant) uniform Push {
    uint first_tile;            // global index of the first tile bound: names the populations
    uint tiles_per_population;
    uint chromosomes;           // per population; lanes past it are padding
} push;

void main() {
    uint tile = gl_WorkGroupID.x;
    uint lane = gl_LocalInvocationID.x;
    uint global_tile = push.first_tile + tile;
    uint population = global_tile / push.tiles_per_population;
    uint chromosome = (global_tile % push.tiles_per_population) * gl_WorkGroupSize.x + lane;
    if (chromosome >= push.chromosomes) return;

    uint row = target_row_of[population] * target_row_stride(GENES, TRANSFORMS);
    float pose[TRANSFORMS];
    for (uint t = 0u; t < TRANSFORMS; ++t) pose[t] = targets[row + t];

    float sum = 0.0;
    for (uint g = 0u; g < GENES; g += TRANSFORMS) {
        for (uint t = 0u; t < TRANSFORMS; ++t) {
            pose[t] += genes[gene_index(tile, lane, g + t, GENES, gl_WorkGroupSize.x)];
            sum += cost_term(COST_KIND, pose[t], targets[row + TRANSFORMS + g + t]);
        }
    }
    costs[chromosome_index(tile, lane, gl_WorkGroupSize.x)] = cost_finish(COST_KIND, sum, GENES);
}
