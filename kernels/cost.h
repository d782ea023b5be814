// The per-gene terms of a chromosome's cost. The paper's Eq. 1 (its formula is lost in the text) is read as the
// mean absolute difference between learnt and original values; RMSE is the second choice.
// A chromosome's genes are increments: the learnt value of a transformation is its base value plus the running
// sum of its increments up to that gene's frame (kernels/layout.h names the indices).
#ifndef POPENGINE_KERNELS_COST_H
#define POPENGINE_KERNELS_COST_H
#include "common.h"
#include "lanes.h"

const uint COST_MEAN_ABSOLUTE = 0u;
const uint COST_ROOT_MEAN_SQUARE = 1u;

KERNEL_FN lane_float cost_term(uint kind, lane_float learnt, float original) {
    KERNEL_PRECISE lane_float d = learnt - original;
    KERNEL_PRECISE lane_float square = d * d;
    return kind == COST_ROOT_MEAN_SQUARE ? square : abs(d);
}

// One gene of a chromosome, in gene order: the learnt value moves by the gene, the sum takes its term.
KERNEL_FN void cost_step(uint kind, KERNEL_INOUT(lane_float) learnt, lane_float gene, float original,
                         KERNEL_INOUT(lane_float) term_sum) {
    KERNEL_PRECISE lane_float moved = learnt + gene;
    KERNEL_PRECISE lane_float sum = term_sum + cost_term(kind, moved, original);
    learnt = moved;
    term_sum = sum;
}

KERNEL_FN lane_float cost_finish(uint kind, lane_float term_sum, uint gene_count) {
    lane_float mean = term_sum / float(gene_count);
    return kind == COST_ROOT_MEAN_SQUARE ? sqrt(mean) : mean;
}

#endif
