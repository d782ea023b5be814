// The per-gene terms of a chromosome's cost. The paper's Eq. 1 (its formula is lost in the text) is read as the
// mean absolute difference between learnt and original values; RMSE is the second choice.
// A chromosome's genes are increments: the learnt value of a transformation is its base value plus the running
// sum of its increments up to that gene's frame (kernels/layout.h names the indices).
#ifndef POPENGINE_KERNELS_COST_H
#define POPENGINE_KERNELS_COST_H
#include "common.h"

const uint COST_MEAN_ABSOLUTE = 0u;
const uint COST_ROOT_MEAN_SQUARE = 1u;

KERNEL_FN float cost_term(uint kind, float learnt, float original) {
    float d = learnt - original;
    return kind == COST_ROOT_MEAN_SQUARE ? d * d : abs(d);
}

KERNEL_FN float cost_finish(uint kind, float term_sum, uint gene_count) {
    float mean = term_sum / float(gene_count);
    return kind == COST_ROOT_MEAN_SQUARE ? sqrt(mean) : mean;
}

#endif
