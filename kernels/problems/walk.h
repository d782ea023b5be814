// The paper's problem: a chromosome's genes are increments of the walk's transformations, and its cost compares
// the motion they make with the reference. The paper's Eq. 1 (its formula is lost in the text) is read as the
// mean absolute difference between learnt and original values; RMSE is the second choice (GA_COST_KIND).
// The learnt value of transformation t is its base value plus the running sum of its increments up to that
// gene's frame; the data row holds the GA_TRANSFORMS base values, then the GA_GENES originals.
#ifndef POPENGINE_KERNELS_PROBLEMS_WALK_H
#define POPENGINE_KERNELS_PROBLEMS_WALK_H

#define PROBLEM_DATA_LENGTH(genes, transforms) ((transforms) + (genes))

const uint COST_MEAN_ABSOLUTE = 0u;
const uint COST_ROOT_MEAN_SQUARE = 1u;

struct ProblemCost {
    lane_float pose[GA_POSE_SIZE];   // the learnt value of each transformation so far
    lane_float term_sum;
};

KERNEL_FN void problem_start(GA_CONTEXT_PARAM KERNEL_OUT(ProblemCost) cost) {
    for (uint t = 0u; t < GA_TRANSFORMS; ++t) cost.pose[t] = lanes_f(PROBLEM_DATA(t));
    cost.term_sum = lanes_f(0.0f);
}

KERNEL_FN void problem_gene(GA_CONTEXT_PARAM KERNEL_INOUT(ProblemCost) cost, uint i, uint t, lane_float gene) {
    KERNEL_PRECISE lane_float learnt = cost.pose[t] + gene;
    KERNEL_PRECISE lane_float d = learnt - PROBLEM_DATA(GA_TRANSFORMS + i);
    KERNEL_PRECISE lane_float square = d * d;
    KERNEL_PRECISE lane_float sum = cost.term_sum + (GA_COST_KIND == COST_ROOT_MEAN_SQUARE ? square : abs(d));
    cost.pose[t] = learnt;
    cost.term_sum = sum;
}

KERNEL_FN lane_float problem_finish(GA_CONTEXT_PARAM ProblemCost cost) {
    lane_float mean = cost.term_sum / float(GA_GENES);
    return GA_COST_KIND == COST_ROOT_MEAN_SQUARE ? sqrt(mean) : mean;
}

#endif
