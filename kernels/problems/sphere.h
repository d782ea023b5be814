// Sphere: sum of x_i^2, the smoothest benchmark; minimum 0 at x = 0.
#ifndef POPENGINE_KERNELS_PROBLEMS_SPHERE_H
#define POPENGINE_KERNELS_PROBLEMS_SPHERE_H

struct ProblemCost {
    lane_float sum;
};

KERNEL_FN void problem_start(GA_CONTEXT_PARAM KERNEL_OUT(ProblemCost) cost) { cost.sum = lanes_f(0.0f); }

KERNEL_FN void problem_gene(GA_CONTEXT_PARAM KERNEL_INOUT(ProblemCost) cost, uint i, uint t, lane_float gene) {
    KERNEL_PRECISE lane_float sum = cost.sum + gene * gene;
    cost.sum = sum;
}

KERNEL_FN lane_float problem_finish(GA_CONTEXT_PARAM ProblemCost cost) { return cost.sum; }

#endif
