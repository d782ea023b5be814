// Ackley: -20 exp(-0.2 sqrt(mean x_i^2)) - exp(mean cos(2 pi x_i)) + 20 + e, nearly flat far out with a deep
// funnel at the global minimum 0 at x = 0.
#ifndef POPENGINE_KERNELS_PROBLEMS_ACKLEY_H
#define POPENGINE_KERNELS_PROBLEMS_ACKLEY_H
#include "problem_math.h"

struct ProblemCost {
    lane_float squares;
    lane_float cosines;
};

KERNEL_FN void problem_start(GA_CONTEXT_PARAM KERNEL_OUT(ProblemCost) cost) {
    cost.squares = lanes_f(0.0f);
    cost.cosines = lanes_f(0.0f);
}

KERNEL_FN void problem_gene(GA_CONTEXT_PARAM KERNEL_INOUT(ProblemCost) cost, uint i, uint t, lane_float gene) {
    KERNEL_PRECISE lane_float squares = cost.squares + gene * gene;
    KERNEL_PRECISE lane_float cosines = cost.cosines + portable_cos_turns(gene);
    cost.squares = squares;
    cost.cosines = cosines;
}

// 20 + e is one literal: glslang folds a constant sum in double precision, C++ in float, which differ by an ulp.
// Rounding may leave the optimum a few ulps below 0: costs are kept >= 0.
KERNEL_FN lane_float problem_finish(GA_CONTEXT_PARAM ProblemCost cost) {
    KERNEL_PRECISE lane_float spread = -0.2f * sqrt(cost.squares / float(GA_GENES));
    KERNEL_PRECISE lane_float cost_value =
        (-20.0f * portable_exp(spread) - portable_exp(cost.cosines / float(GA_GENES))) + 22.7182818f;
    return lane_max(cost_value, lanes_f(0.0f));
}

#endif
