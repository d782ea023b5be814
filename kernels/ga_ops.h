// The GA's operations on chromosomes, written once for every backend: a pair's two children (mating, mutation,
// cost, fused in one pass over the genes), an initial candidate, a stored chromosome's cost. Each function works
// on one lane or on several side by side (kernels/lanes.h): the gene loops have the same trip count in every
// lane, the mating is the same for every lane (it is a population's), and per-lane events (a mutation) are
// selects, so a SIMD build runs 16 pairs where the shaders run one, and llvmpipe, which runs both sides of a
// branch its lanes disagree on, runs no code a lane does not need.
//
// The cost is the problem's (kernels/problems/): the build puts a header named popengine_problem.h on the
// include path that includes the problem's kernel (cmake/popengine_problem.cmake), which defines
//   struct ProblemCost            the running state of one chromosome's cost, lane-wide values
//   void problem_start(GA_CONTEXT_PARAM KERNEL_OUT(ProblemCost) cost)
//   void problem_gene(GA_CONTEXT_PARAM KERNEL_INOUT(ProblemCost) cost, uint i, uint t, lane_float gene)
//                                 gene i, called for i = 0 .. GA_GENES - 1 in order; t = i % GA_TRANSFORMS
//   lane_float problem_finish(GA_CONTEXT_PARAM ProblemCost cost)
// and may read GA_GENES, GA_TRANSFORMS, GA_COST_KIND and PROBLEM_DATA (within the row the problem was given).
//
// The includer says where the data is (as kernels/ql.h's includers do):
//   GA_GENES, GA_TRANSFORMS, GA_COST_KIND   uint: genes per chromosome, the gene loop's period (the walk's
//                                 transformations per frame; 1 elsewhere), the walk's COST_* kind
//   GA_POSE_SIZE                  a constant >= GA_TRANSFORMS: the size of the walk's running-pose arrays
//   GA_GENE(slot, g)              lane_float: gene g (uint) of the chromosome in `slot` (lane_uint)
//   GA_STORE_GENE(slot, g, value, mask)   gene g of `slot` = value, in the lanes where mask holds
//   PROBLEM_DATA(i)               float: value i of the population's data row (the walk: base pose, then originals)
//   GA_MUTATION_THRESHOLD         uint: the population's round(rate * 2^24) (host/backend.hpp mutation_threshold)
//   GA_GENE_RANGE(t)              lane_float: m_t (t uint), the population's range of genes i with
//                                 i % GA_TRANSFORMS = t: initial and mutated genes are uniform in [-m_t, m_t)
//   GA_CONTEXT_PARAM, GA_CONTEXT_ARG   how the data reaches the functions (nothing in GLSL)
#ifndef POPENGINE_KERNELS_GA_OPS_H
#define POPENGINE_KERNELS_GA_OPS_H
#include "common.h"
#include "ga.h"
#include "lanes.h"
#include "philox.h"
#include "popengine_problem.h"

// What every lane shares: one population's settings this generation.
struct GaUniforms {
    uint mating;          // MATING_*
    float blend_rate;     // b of Eq. 3; negative: drawn per gene
    uint random_stream;   // the population's name among every process's populations
    uint key_x;           // the seed's low and high words
    uint key_y;
    uint generation;
};

// One pair of survivors and the slots their two children (2k and 2k+1) overwrite, per lane.
struct GaPair {
    lane_uint father;
    lane_uint mother;
    lane_uint first_child;    // child 2k: (father, mother)
    lane_uint second_child;   // child 2k+1: the same draws, the parents' roles swapped
    lane_uint index;          // k, the pair's index within its population this generation
    lane_mask write_first;    // a pair may be bred for one of its children only
    lane_mask write_second;
};

// Gene i of a child after mutation: redrawn uniform in [-m, m) (from the top 24 bits of `value_word`) where its
// 24-bit decision word is below `threshold`. The decision's top 16 bits come from `decision_high`, its low 8 from
// the value word's low 8, which the value does not read, so decision and value are independent.
KERNEL_FN lane_float ga_mutated(lane_float gene, lane_uint value_word, lane_uint decision_high, uint threshold,
                                lane_float range) {
    lane_uint decision = (decision_high << 8u) | (value_word & 0xFFu);
    return lane_select(decision < threshold, philox_symmetric(value_word, range), gene);
}

// Block `block` of a pair's draws: two crossover cuts, or uniform-crossover masks, in order.
KERNEL_FN PhiloxBlock ga_pair_block(GaUniforms u, lane_uint pair_index, uint block) {
    return philox_block(philox_counter(lanes_u(block), pair_index, lanes_u(u.random_stream),
                                       lanes_u(stream_tag(u.generation, PURPOSE_PAIR_DRAWS))),
                        u.key_x, u.key_y);
}

// The pair's gene stream: xoshiro128** (Blackman and Vigna, "Scrambled linear pseudorandom number generators",
// ACM TOMS 2021) from a state that is the pair's Philox block. A step is a dozen integer operations where a
// Philox block is some hundred and fifty, and the gene loop takes four words a gene. (The one state
// it cannot leave, all zero, is drawn with probability 2^-128.)
KERNEL_FN PhiloxBlock ga_gene_stream(GaUniforms u, lane_uint pair_index) {
    return philox_block(philox_counter(lanes_u(0u), pair_index, lanes_u(u.random_stream),
                                       lanes_u(stream_tag(u.generation, PURPOSE_GENE_DRAWS))),
                        u.key_x, u.key_y);
}

// Two-point crossover's segment [low, high): its two cuts are distinct points of 1 .. G - 1 (drawn from words x
// and y, every pair equally likely), so each child takes genes of both parents. G = 2 swaps gene 1, G = 1 nothing.
KERNEL_FN void ga_crossover_cuts(GA_CONTEXT_PARAM lane_uint x, lane_uint y, KERNEL_OUT(lane_uint) low,
                                 KERNEL_OUT(lane_uint) high) {
    if (GA_GENES < 3u) {
        low = lanes_u(1u);
        high = lanes_u(GA_GENES);
        return;
    }
    uint points = GA_GENES - 1u;
    lane_uint first = 1u + x % points;
    lane_uint second = 1u + (first + y % (points - 1u)) % points;
    low = lane_min(first, second);
    high = lane_max(first, second);
}

// Both children of a pair, gene after gene: mated (two-point crossover, uniform crossover or blending), mutated,
// written and costed, each parent's gene read once. Each gene pair takes four words of the pair's gene stream
// (ga_gene_stream): the blend factor (drawn in every mating, so the stream's layout is one), each child's mutated
// value and, shared, the children's mutation decisions; so every lane does the same work at every gene, with no
// loop whose trip count depends on a lane's draws. Skipping the blend word where b is fixed costs more than it
// saves: the stream's state then moves under a branch, and the loop keeps it in memory.
KERNEL_FN void ga_breed_pair(GA_CONTEXT_PARAM GaUniforms u, GaPair pair, KERNEL_OUT(lane_float) first_cost,
                             KERNEL_OUT(lane_float) second_cost) {
    PhiloxBlock draws;
    lane_uint first_cut = lanes_u(0u);
    lane_uint second_cut = lanes_u(0u);
    if (u.mating == MATING_TWO_POINT) {
        draws = ga_pair_block(u, pair.index, 0u);
        ga_crossover_cuts(GA_CONTEXT_ARG draws.x, draws.y, first_cut, second_cut);
    }
    lane_uint crossover_mask = lanes_u(0u);
    PhiloxBlock stream = ga_gene_stream(u, pair.index);
    uint threshold = GA_MUTATION_THRESHOLD;
    ProblemCost first_running;
    ProblemCost second_running;
    problem_start(GA_CONTEXT_ARG first_running);
    problem_start(GA_CONTEXT_ARG second_running);
    for (uint g = 0u; g < GA_GENES; g += GA_TRANSFORMS) {
        for (uint t = 0u; t < GA_TRANSFORMS; ++t) {
            uint i = g + t;
            lane_uint blend_word = xoshiro_next(stream);
            lane_uint first_value = xoshiro_next(stream);
            lane_uint second_value = xoshiro_next(stream);
            lane_uint decisions = xoshiro_next(stream);
            lane_float father = GA_GENE(pair.father, i);
            lane_float mother = GA_GENE(pair.mother, i);
            lane_float first;
            lane_float second;
            if (u.mating == MATING_BLEND) {
                lane_float b = u.blend_rate < 0.0f ? philox_unit_float(blend_word) : lanes_f(u.blend_rate);
                first = blend(b, father, mother);
                second = blend(b, mother, father);
            } else {
                lane_mask other;
                if (u.mating == MATING_TWO_POINT) {
                    other = i >= first_cut && i < second_cut;
                } else {
                    if (i % 32u == 0u) {
                        if (i % 128u == 0u) draws = ga_pair_block(u, pair.index, i / 128u);
                        crossover_mask = philox_word(draws, (i / 32u) % 4u);
                    }
                    other = ((crossover_mask >> (i % 32u)) & 1u) == 1u;
                }
                first = lane_select(other, mother, father);
                second = lane_select(other, father, mother);
            }
            lane_float range = GA_GENE_RANGE(t);
            first = ga_mutated(first, first_value, decisions >> 16u, threshold, range);
            second = ga_mutated(second, second_value, decisions & 0xFFFFu, threshold, range);
            GA_STORE_GENE(pair.first_child, i, first, pair.write_first);
            GA_STORE_GENE(pair.second_child, i, second, pair.write_second);
            problem_gene(GA_CONTEXT_ARG first_running, i, t, first);
            problem_gene(GA_CONTEXT_ARG second_running, i, t, second);
        }
    }
    first_cost = problem_finish(GA_CONTEXT_ARG first_running);
    second_cost = problem_finish(GA_CONTEXT_ARG second_running);
}

// Initial candidate `candidate` of a population: its genes drawn in order from its own stream, written to `slot`
// where `store` holds (scoring rounds only cost them), and its cost.
KERNEL_FN lane_float ga_initial_candidate(GA_CONTEXT_PARAM GaUniforms u, lane_uint candidate, lane_uint slot,
                                          lane_mask store) {
    ProblemCost running;
    problem_start(GA_CONTEXT_ARG running);
    PhiloxBlock words;
    for (uint g = 0u; g < GA_GENES; g += GA_TRANSFORMS) {
        for (uint t = 0u; t < GA_TRANSFORMS; ++t) {
            uint i = g + t;
            if (i % 4u == 0u) {
                words = philox_block(philox_counter(lanes_u(i / 4u), candidate, lanes_u(u.random_stream),
                                                    lanes_u(stream_tag(0u, PURPOSE_INITIAL_GENES))),
                                     u.key_x, u.key_y);
            }
            lane_float gene = philox_symmetric(philox_word(words, i % 4u), GA_GENE_RANGE(t));
            GA_STORE_GENE(slot, i, gene, store);
            problem_gene(GA_CONTEXT_ARG running, i, t, gene);
        }
    }
    return problem_finish(GA_CONTEXT_ARG running);
}

// The cost of the chromosome stored in `slot`.
KERNEL_FN lane_float ga_chromosome_cost(GA_CONTEXT_PARAM lane_uint slot) {
    ProblemCost running;
    problem_start(GA_CONTEXT_ARG running);
    for (uint g = 0u; g < GA_GENES; g += GA_TRANSFORMS) {
        for (uint t = 0u; t < GA_TRANSFORMS; ++t) problem_gene(GA_CONTEXT_ARG running, g + t, t, GA_GENE(slot, g + t));
    }
    return problem_finish(GA_CONTEXT_ARG running);
}

#endif
