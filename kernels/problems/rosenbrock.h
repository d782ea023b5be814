// Rosenbrock: sum over i < n - 1 of 100 (x_{i+1} - x_i^2)^2 + (1 - x_i)^2, a curved narrow valley; minimum 0
// at x = (1, ..., 1).
#ifndef POPENGINE_KERNELS_PROBLEMS_ROSENBROCK_H
#define POPENGINE_KERNELS_PROBLEMS_ROSENBROCK_H

struct ProblemCost {
    lane_float previous;   // x_{i-1}
    lane_float sum;
};

KERNEL_FN void problem_start(GA_CONTEXT_PARAM KERNEL_OUT(ProblemCost) cost) {
    cost.previous = lanes_f(0.0f);
    cost.sum = lanes_f(0.0f);
}

KERNEL_FN void problem_gene(GA_CONTEXT_PARAM KERNEL_INOUT(ProblemCost) cost, uint i, uint t, lane_float gene) {
    if (i > 0u) {
        KERNEL_PRECISE lane_float valley = gene - cost.previous * cost.previous;
        KERNEL_PRECISE lane_float off_one = 1.0f - cost.previous;
        KERNEL_PRECISE lane_float sum = cost.sum + (100.0f * (valley * valley) + off_one * off_one);
        cost.sum = sum;
    }
    cost.previous = gene;
}

KERNEL_FN lane_float problem_finish(GA_CONTEXT_PARAM ProblemCost cost) { return cost.sum; }

#endif
