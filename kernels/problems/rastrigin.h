// Rastrigin: 10 n + sum of (x_i^2 - 10 cos(2 pi x_i)), a regular field of local minima around the global
// minimum 0 at x = 0. Summed as x_i^2 + 10 (1 - cos(2 pi x_i)), every term >= 0.
#ifndef POPENGINE_KERNELS_PROBLEMS_RASTRIGIN_H
#define POPENGINE_KERNELS_PROBLEMS_RASTRIGIN_H
#include "problem_math.h"

struct ProblemCost {
    lane_float sum;
};

KERNEL_FN void problem_start(GA_CONTEXT_PARAM KERNEL_OUT(ProblemCost) cost) { cost.sum = lanes_f(0.0f); }

KERNEL_FN void problem_gene(GA_CONTEXT_PARAM KERNEL_INOUT(ProblemCost) cost, uint i, uint t, lane_float gene) {
    KERNEL_PRECISE lane_float sum = cost.sum + (gene * gene + 10.0f * (1.0f - portable_cos_turns(gene)));
    cost.sum = sum;
}

KERNEL_FN lane_float problem_finish(GA_CONTEXT_PARAM ProblemCost cost) { return cost.sum; }

#endif
