// The GA's operations on chromosomes, written once for every backend: a pair's two children (mating, mutation,
// cost, fused in one pass over the genes), an initial candidate, a stored chromosome's cost. Each function works
// on one lane or on several side by side (kernels/lanes.h): the gene loops have the same trip count in every
// lane, the mating is the same for every lane (it is a population's), and per-lane events (a mutation) are
// selects, so a SIMD build runs 16 pairs where the shaders run one.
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
//   GA_MUTATION_THRESHOLD(i)      lane_uint: threshold i (lane_uint) of the population's mutation table
//   GA_GENE_RANGE(t)              lane_float: m_t, the population's range of genes i with i % GA_TRANSFORMS = t
//                                 (lane_uint): initial and mutated genes are uniform in [-m_t, m_t)
//   GA_OVERLAY_CLEAR(child), GA_OVERLAY_STORE(child, g, bits, mask), GA_OVERLAY_LOAD(child, g)
//                                 a pair's scratch, per child (0 or 1) and gene: the bits of a mutated value, or
//                                 GA_NOT_MUTATED; g is lane_uint for a store, uint for a load
//   GA_MUTATE_IN_GENE_LOOP        defined (one lane only): mutations are drawn as the gene loop reaches them,
//                                 and the overlay is not used
//   GA_CONTEXT_PARAM, GA_CONTEXT_ARG   how the data reaches the functions (nothing in GLSL)
#ifndef POPENGINE_KERNELS_GA_OPS_H
#define POPENGINE_KERNELS_GA_OPS_H
#include "common.h"
#include "ga.h"
#include "lanes.h"
#include "philox.h"
#include "popengine_problem.h"

// An overlay entry no mutation wrote: a NaN's bits, which no mutated value has.
const uint GA_NOT_MUTATED = 0xFFFFFFFFu;

// What every lane shares: one population's settings this generation.
struct GaUniforms {
    uint mating;          // MATING_*
    float blend_rate;     // b of Eq. 3; negative: drawn per gene
    uint random_stream;   // the population's name among every process's populations
    float skip_scale;     // 1 / log2(1 - mutation rate) (mutation_skip_scale()): ga_mutation_skip's first guess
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

// How many genes to pass over before the next mutated one: the count of the geometric distribution's cumulative
// thresholds <= a 31-bit word, exact in integers so every backend mutates the same genes. A branch-free binary
// search: the thresholds ascend, so the count grows by each power of two whose last entry is still <= the word.
// Every power of two from 2^31 down is tried (those past GA_GENES probe past the table and change nothing), so
// the loop's trip count is a constant the shader compiler unrolls: llvmpipe counts every pass of a loop it keeps,
// even one no lane takes, against its 65,535 an invocation, and the breed reaches this once per mutation.
KERNEL_FN lane_uint ga_mutation_skip_search(GA_CONTEXT_PARAM lane_uint u) {
    lane_uint count = lanes_u(0u);
    for (uint bit = 32u; bit > 0u; --bit) {
        uint step = 1u << (bit - 1u);
        lane_uint probe = count + step;
        lane_uint last = GA_MUTATION_THRESHOLD(lane_min(probe, lanes_u(GA_GENES)) - 1u);
        lane_uint threshold = lane_select(probe <= GA_GENES, last, lanes_u(0xFFFFFFFFu));
        count = lane_select(threshold <= u, probe, count);
    }
    return count;
}

// Threshold `shifted - 2` of the table, with sentinels past its ends: before it every word passes (0), after it
// none does (0xFFFFFFFF).
KERNEL_FN lane_uint ga_threshold_around(GA_CONTEXT_PARAM lane_uint shifted) {
    lane_uint t = GA_MUTATION_THRESHOLD(lane_min(lane_max(shifted, lanes_u(2u)) - 2u, lanes_u(GA_GENES - 1u)));
    t = lane_select(shifted < 2u, lanes_u(0u), t);
    return lane_select(shifted >= GA_GENES + 2u, lanes_u(0xFFFFFFFFu), t);
}

// The same count, found faster: the inverse of the distribution, log2(p) / log2(1 - rate) with p = 1 - u / 2^31
// (skip_scale = 1 / log2(1 - rate)), lands within a gene of it. With the four thresholds around the guess g, the
// count is g - 1 plus those of T[g - 1], T[g] that are <= u, exactly when T[g - 2] <= u < T[g + 1]; lanes the
// guess missed by more (lane_log2 is an approximation on some builds) take the search.
KERNEL_FN lane_uint ga_mutation_skip(GA_CONTEXT_PARAM float skip_scale, lane_uint word) {
    lane_uint u = word >> 1u;
    lane_float p = lane_to_float(lanes_u(0x80000000u) - u) * (1.0f / 2147483648.0f);
    lane_float inverse = lane_min(lane_log2(p) * skip_scale, lanes_f(float(GA_GENES)));
    lane_uint guess = lane_to_uint(lane_max(inverse, lanes_f(0.0f)));
    lane_uint below_below = ga_threshold_around(GA_CONTEXT_ARG guess);
    lane_uint below = ga_threshold_around(GA_CONTEXT_ARG guess + 1u);
    lane_uint at = ga_threshold_around(GA_CONTEXT_ARG guess + 2u);
    lane_uint above = ga_threshold_around(GA_CONTEXT_ARG guess + 3u);
    lane_uint count = guess - 1u + lane_select(below <= u, lanes_u(1u), lanes_u(0u)) +
                      lane_select(at <= u, lanes_u(1u), lanes_u(0u));
    lane_mask exact = below_below <= u && above > u;
    if (lane_any(!exact)) count = lane_select(exact, count, ga_mutation_skip_search(GA_CONTEXT_ARG u));
    return count;
}

// A child's mutations in gene order: its stream's words in order are the first skip, then for each mutation its
// value and the skip to the next; gene positions are the skips' running sums. The cursor is at the next
// mutation: `position` (GA_GENES or more: none left), its value in word `word` of the stream.
struct GaMutationCursor {
    PhiloxBlock counter;
    PhiloxBlock words;   // block word / 4 of the stream
    uint word;
    lane_uint position;
};

KERNEL_FN void ga_next_mutation_word(GaUniforms u, KERNEL_INOUT(GaMutationCursor) c) {
    c.word += 1u;
    if (c.word % 4u == 0u) {
        c.counter.x = lanes_u(c.word / 4u);
        c.words = philox_block(c.counter, u.key_x, u.key_y);
    }
}

KERNEL_FN GaMutationCursor ga_first_mutation(GA_CONTEXT_PARAM GaUniforms u, lane_uint child_index) {
    GaMutationCursor c;
    c.counter = philox_counter(lanes_u(0u), child_index, lanes_u(u.random_stream),
                               lanes_u(stream_tag(u.generation, PURPOSE_MUTATION)));
    c.words = philox_block(c.counter, u.key_x, u.key_y);
    c.position = ga_mutation_skip(GA_CONTEXT_ARG u.skip_scale, c.words.x);
    c.word = 1u;
    return c;
}

// The mutated value at the cursor's position.
KERNEL_FN lane_float ga_mutation_value(GA_CONTEXT_PARAM GaMutationCursor c) {
    return philox_symmetric(philox_word(c.words, c.word % 4u), GA_GENE_RANGE(c.position % GA_TRANSFORMS));
}

// Past the mutation at the cursor, in the lanes where `mutates` holds; every lane's stream moves two words.
KERNEL_FN void ga_advance_mutation(GA_CONTEXT_PARAM GaUniforms u, KERNEL_INOUT(GaMutationCursor) c, lane_mask mutates) {
    ga_next_mutation_word(u, c);
    lane_uint next = c.position + 1u + ga_mutation_skip(GA_CONTEXT_ARG u.skip_scale, philox_word(c.words, c.word % 4u));
    c.position = lane_select(mutates, next, c.position);
    ga_next_mutation_word(u, c);
}

// A child's mutations, drawn before its genes into its overlay (GA_OVERLAY_STORE), where the gene loop finds
// them. Every lane spends two words per mutation, so the stream moves in step across lanes; the loop runs until
// every lane has passed the last gene.
KERNEL_FN void ga_draw_mutations(GA_CONTEXT_PARAM GaUniforms u, uint child, lane_uint child_index) {
    GA_OVERLAY_CLEAR(child);
    GaMutationCursor c = ga_first_mutation(GA_CONTEXT_ARG u, child_index);
    while (lane_any(c.position < GA_GENES)) {
        lane_mask mutates = c.position < GA_GENES;
        GA_OVERLAY_STORE(child, c.position, lane_float_to_bits(ga_mutation_value(GA_CONTEXT_ARG c)), mutates);
        ga_advance_mutation(GA_CONTEXT_ARG u, c, mutates);
    }
}

// Gene i of a child after mutation, taken from its cursor as the gene loop reaches it (GA_MUTATE_IN_GENE_LOOP):
// no overlay, and so no scratch of G words per child. One lane only (the shaders): the cursor's stream word is
// the lanes', and lanes mutate at different genes.
#ifdef GA_MUTATE_IN_GENE_LOOP
KERNEL_FN lane_float ga_mutated_in_order(GA_CONTEXT_PARAM GaUniforms u, KERNEL_INOUT(GaMutationCursor) c, uint i,
                                         lane_float gene) {
    lane_float result = gene;
    if (c.position == i) {
        result = ga_mutation_value(GA_CONTEXT_ARG c);
        ga_advance_mutation(GA_CONTEXT_ARG u, c, true);
    }
    return result;
}
#endif

// Gene i of a child after mutation: its overlay's value where it mutates.
KERNEL_FN lane_float ga_mutated(GA_CONTEXT_PARAM uint child, uint i, lane_float gene) {
    lane_uint overlay = GA_OVERLAY_LOAD(child, i);
    return lane_select(overlay == GA_NOT_MUTATED, gene, lane_bits_to_float(overlay));
}

// Block `block` of a pair's draws: two crossover cuts, or uniform-crossover masks, or blend factors, in order.
KERNEL_FN PhiloxBlock ga_pair_block(GaUniforms u, lane_uint pair_index, uint block) {
    return philox_block(philox_counter(lanes_u(block), pair_index, lanes_u(u.random_stream),
                                       lanes_u(stream_tag(u.generation, PURPOSE_PAIR_DRAWS))),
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
// written and costed, each parent's gene read once.
KERNEL_FN void ga_breed_pair(GA_CONTEXT_PARAM GaUniforms u, GaPair pair, KERNEL_OUT(lane_float) first_cost,
                             KERNEL_OUT(lane_float) second_cost) {
    PhiloxBlock draws = ga_pair_block(u, pair.index, 0u);
    lane_uint first_cut;
    lane_uint second_cut;
    ga_crossover_cuts(GA_CONTEXT_ARG draws.x, draws.y, first_cut, second_cut);
    lane_uint crossover_mask = lanes_u(0u);
#ifdef GA_MUTATE_IN_GENE_LOOP
    GaMutationCursor first_mutations = ga_first_mutation(GA_CONTEXT_ARG u, pair.index * 2u);
    GaMutationCursor second_mutations = ga_first_mutation(GA_CONTEXT_ARG u, pair.index * 2u + 1u);
#else
    ga_draw_mutations(GA_CONTEXT_ARG u, 0u, pair.index * 2u);
    ga_draw_mutations(GA_CONTEXT_ARG u, 1u, pair.index * 2u + 1u);
#endif
    ProblemCost first_running;
    ProblemCost second_running;
    problem_start(GA_CONTEXT_ARG first_running);
    problem_start(GA_CONTEXT_ARG second_running);
    for (uint g = 0u; g < GA_GENES; g += GA_TRANSFORMS) {
        for (uint t = 0u; t < GA_TRANSFORMS; ++t) {
            uint i = g + t;
            lane_float father = GA_GENE(pair.father, i);
            lane_float mother = GA_GENE(pair.mother, i);
            lane_float first;
            lane_float second;
            if (u.mating == MATING_BLEND) {
                lane_float b = lanes_f(u.blend_rate);
                if (u.blend_rate < 0.0f) {
                    if (i % 4u == 0u) draws = ga_pair_block(u, pair.index, i / 4u);
                    b = philox_unit_float(philox_word(draws, i % 4u));
                }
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
#ifdef GA_MUTATE_IN_GENE_LOOP
            first = ga_mutated_in_order(GA_CONTEXT_ARG u, first_mutations, i, first);
            second = ga_mutated_in_order(GA_CONTEXT_ARG u, second_mutations, i, second);
#else
            first = ga_mutated(GA_CONTEXT_ARG 0u, i, first);
            second = ga_mutated(GA_CONTEXT_ARG 1u, i, second);
#endif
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
            lane_float gene = philox_symmetric(philox_word(words, i % 4u), GA_GENE_RANGE(lanes_u(t)));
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
