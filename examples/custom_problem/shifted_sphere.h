// The example's problem: a shifted sphere, the sum of (x_i - c_i)^2 over the genes, where c is the problem's data
// row (the target point). Its minimum is 0 at x = c, so a run's best chromosome should land on c.
// Written in the kernels/ subset of GLSL and C++ over kernels/lanes.h's lane types: popengine_add_problem()
// compiles it into the shaders for the Vulkan backend and into the CPU backend's lane builds.
#ifndef CUSTOM_PROBLEM_SHIFTED_SPHERE_H
#define CUSTOM_PROBLEM_SHIFTED_SPHERE_H

// It reads one value of the data row per gene: the host refuses a shorter row.
#define PROBLEM_DATA_LENGTH(genes, transforms) (genes)

struct ProblemCost {
    lane_float sum;
};

KERNEL_FN void problem_start(GA_CONTEXT_PARAM KERNEL_OUT(ProblemCost) cost) { cost.sum = lanes_f(0.0f); }

// KERNEL_PRECISE: no fused multiply-add on a GPU either, so both backends compute the same costs.
KERNEL_FN void problem_gene(GA_CONTEXT_PARAM KERNEL_INOUT(ProblemCost) cost, uint i, uint t, lane_float gene) {
    KERNEL_PRECISE lane_float d = gene - PROBLEM_DATA(i);
    KERNEL_PRECISE lane_float sum = cost.sum + d * d;
    cost.sum = sum;
}

KERNEL_FN lane_float problem_finish(GA_CONTEXT_PARAM ProblemCost cost) { return cost.sum; }

#endif
