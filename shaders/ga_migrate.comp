#version 450
// Moves chromosomes between populations without the host: GATHER copies each migrant (genes and cost) from its
// slot in this chunk to the migrants buffer; after a barrier, SCATTER copies migrants over their destination
// slots in this chunk. Sources and destinations may lie in different chunks or buffers.
#extension GL_GOOGLE_include_directive : require
#include "dispatch.h"
#include "layout.h"

layout(local_size_x = SLOT_WORKGROUP_SIZE) in;
layout(constant_id = 0) const uint TILE_WIDTH = 64u;
layout(constant_id = 1) const uint GENES = 150u;
layout(constant_id = 2) const uint SCATTER = 0u;

layout(std430, binding = 0) buffer Genes { float genes[]; };
layout(std430, binding = 1) buffer Costs { float costs[]; };
layout(std430, binding = 2) buffer Migrants { float migrants[]; };   // per migrant: GENES genes, then its cost
layout(std430, binding = 3) readonly buffer Moves { uvec2 moves[]; };  // slot in this chunk, migrant index
layout(std430, binding = 4) readonly buffer Dispatch { GaMigrateDispatch dispatch; };

void main() {
    uint index = gl_GlobalInvocationID.x;
    if (index >= dispatch.move_count) return;
    uint slot = moves[index].x;
    uint migrant = moves[index].y * (GENES + 1u);
    uint tile = slot / TILE_WIDTH;
    uint lane = slot % TILE_WIDTH;
    for (uint g = 0u; g < GENES; ++g) {
        uint at = gene_index(tile, lane, g, GENES, TILE_WIDTH);
        if (SCATTER == 1u) genes[at] = migrants[migrant + g];
        else migrants[migrant + g] = genes[at];
    }
    if (SCATTER == 1u) costs[slot] = migrants[migrant + GENES];
    else migrants[migrant + GENES] = costs[slot];
}
