// Where a gene lives. Chromosomes are stored in tiles of TILE_WIDTH chromosomes ("AoSoA"): inside a tile the
// genes are gene-major, so on a GPU the invocations of a subgroup (one per chromosome) read consecutive
// addresses for the same gene. TILE_WIDTH = 1 is chromosome-major, each chromosome's genes contiguous: the CPU
// backend's and lavapipe's, whose breeds read random parents gene after gene. A population occupies whole tiles;
// a batch is the populations' tiles one after another. Any run of whole tiles can be bound at an offset, which is
// how a batch larger than maxStorageBufferRange is dispatched in chunks.
#ifndef POPENGINE_KERNELS_LAYOUT_H
#define POPENGINE_KERNELS_LAYOUT_H
#include "common.h"

// Index of gene g of the chromosome in lane `lane` of tile `tile`, relative to the first tile bound.
KERNEL_FN uint gene_index(uint tile, uint lane, uint g, uint gene_count, uint tile_width) {
    return (tile * gene_count + g) * tile_width + lane;
}

// Index of a chromosome's cost (or any per-chromosome value) in the same tile order.
KERNEL_FN uint chromosome_index(uint tile, uint lane, uint tile_width) {
    return tile * tile_width + lane;
}

#endif
