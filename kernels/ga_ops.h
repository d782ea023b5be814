// The GA's operations on chromosomes, written once for every backend: a pair's two children (mating, mutation,
// cost, fused in one pass over the genes), an initial candidate, a stored chromosome's cost. Each function works
// on one lane or on several side by side (kernels/lanes.h): the gene loops have the same trip count in every
// lane, the mating is the same for every lane (it is a population's), and per-lane events (a mutation) are
// selects, so a SIMD build runs 16 pairs where the shaders run one.
//
// The includer says where the data is (as kernels/ql.h's includers do):
//   GA_GENES, GA_TRANSFORMS, GA_COST_KIND   uint: genes per chromosome, transforms per frame, COST_* kind
//   GA_POSE_SIZE                  a constant >= GA_TRANSFORMS: the size of the running-pose arrays
//   GA_GENE(slot, g)              lane_float: gene g (uint) of the chromosome in `slot` (lane_uint)
//   GA_STORE_GENE(slot, g, value, mask)   gene g of `slot` = value, in the lanes where mask holds
//   GA_TARGET(i)                  float: value i of the population's targets row (base pose, then originals)
//   GA_MUTATION_THRESHOLD(i)      lane_uint: threshold i (lane_uint) of the population's mutation table
//   GA_CONTEXT_PARAM, GA_CONTEXT_ARG   how the data reaches the functions (nothing in GLSL)
#ifndef POPENGINE_KERNELS_GA_OPS_H
#define POPENGINE_KERNELS_GA_OPS_H
#include "common.h"
#include "cost.h"
#include "ga.h"
#include "lanes.h"
#include "philox.h"

// What every lane shares: one population's settings this generation.
struct GaUniforms {
    uint mating;          // MATING_*
    float blend_rate;     // b of Eq. 3; negative: drawn per gene
    float gene_range;     // m: initial and mutated genes are uniform in [-m, m)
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

// How many genes to pass over before the next mutated one: the count of the geometric distribution's cumulative
// thresholds <= a 31-bit word, exact in integers so every backend mutates the same genes. A branch-free binary
// search: the thresholds ascend, so the count grows by each power of two whose last entry is still <= the word.
KERNEL_FN lane_uint ga_mutation_skip(GA_CONTEXT_PARAM lane_uint word) {
    lane_uint u = word >> 1u;
    lane_uint count = lanes_u(0u);
    uint first_step = 1u;   // the largest power of two <= GA_GENES
    while (first_step * 2u <= GA_GENES) first_step *= 2u;
    for (uint step = first_step; step > 0u; step >>= 1u) {
        lane_uint probe = count + step;
        lane_uint last = GA_MUTATION_THRESHOLD(lane_min(probe, lanes_u(GA_GENES)) - 1u);
        lane_uint threshold = lane_select(probe <= GA_GENES, last, lanes_u(0xFFFFFFFFu));
        count = lane_select(threshold <= u, probe, count);
    }
    return count;
}

// A child's mutation stream: words drawn in order, two per mutation (its value, then the skip to the next).
struct GaMutation {
    PhiloxBlock counter;    // (block, child index, random stream, tag)
    PhiloxBlock words;
    lane_uint next_word;    // 0 to 3
    lane_uint next_gene;    // the next gene it mutates; GA_GENES or more: none left
};

KERNEL_FN lane_uint ga_mutation_word(GaMutation m) {
    return lane_select(m.next_word == 0u, m.words.x,
                       lane_select(m.next_word == 1u, m.words.y, lane_select(m.next_word == 2u, m.words.z, m.words.w)));
}

// Moves the stream on by a word in the lanes where `where` holds.
KERNEL_FN GaMutation ga_mutation_advance(GaUniforms u, GaMutation m, lane_mask where) {
    m.next_word = m.next_word + lane_select(where, lanes_u(1u), lanes_u(0u));
    lane_mask wrap = m.next_word == 4u;
    if (lane_any(wrap)) {
        m.counter.x = m.counter.x + lane_select(wrap, lanes_u(1u), lanes_u(0u));
        PhiloxBlock fresh = philox_block(m.counter, u.key_x, u.key_y);
        m.words.x = lane_select(wrap, fresh.x, m.words.x);
        m.words.y = lane_select(wrap, fresh.y, m.words.y);
        m.words.z = lane_select(wrap, fresh.z, m.words.z);
        m.words.w = lane_select(wrap, fresh.w, m.words.w);
        m.next_word = lane_select(wrap, lanes_u(0u), m.next_word);
    }
    return m;
}

KERNEL_FN GaMutation ga_mutation_begin(GA_CONTEXT_PARAM GaUniforms u, lane_uint child) {
    GaMutation m;
    m.counter = philox_counter(lanes_u(0u), child, lanes_u(u.random_stream),
                               lanes_u(stream_tag(u.generation, PURPOSE_MUTATION)));
    m.words = philox_block(m.counter, u.key_x, u.key_y);
    m.next_gene = ga_mutation_skip(GA_CONTEXT_ARG m.words.x);
    m.next_word = lanes_u(1u);
    return m;
}

// Gene i after mutation: a fresh uniform value where the stream says gene i mutates.
KERNEL_FN lane_float ga_mutated(GA_CONTEXT_PARAM GaUniforms u, uint i, lane_float gene, KERNEL_INOUT(GaMutation) m) {
    lane_mask hit = m.next_gene == i;
    if (lane_any(hit)) {
        gene = lane_select(hit, philox_symmetric(ga_mutation_word(m), u.gene_range), gene);
        m = ga_mutation_advance(u, m, hit);
        m.next_gene = lane_select(hit, ga_mutation_skip(GA_CONTEXT_ARG ga_mutation_word(m)) + (i + 1u), m.next_gene);
        m = ga_mutation_advance(u, m, hit);
    }
    return gene;
}

// Block `block` of a pair's draws: two crossover cuts, or uniform-crossover masks, or blend factors, in order.
KERNEL_FN PhiloxBlock ga_pair_block(GaUniforms u, lane_uint pair_index, uint block) {
    return philox_block(philox_counter(lanes_u(block), pair_index, lanes_u(u.random_stream),
                                       lanes_u(stream_tag(u.generation, PURPOSE_PAIR_DRAWS))),
                        u.key_x, u.key_y);
}

// Both children of a pair, gene after gene: mated (two-point crossover, uniform crossover or blending), mutated,
// written and costed against the running pose, each parent's gene read once.
KERNEL_FN void ga_breed_pair(GA_CONTEXT_PARAM GaUniforms u, GaPair pair, KERNEL_OUT(lane_float) first_cost,
                             KERNEL_OUT(lane_float) second_cost) {
    PhiloxBlock draws = ga_pair_block(u, pair.index, 0u);
    lane_uint first_cut = lane_min(draws.x % (GA_GENES + 1u), draws.y % (GA_GENES + 1u));
    lane_uint second_cut = lane_max(draws.x % (GA_GENES + 1u), draws.y % (GA_GENES + 1u));
    lane_uint crossover_mask = lanes_u(0u);
    GaMutation first_mutation = ga_mutation_begin(GA_CONTEXT_ARG u, pair.index * 2u);
    GaMutation second_mutation = ga_mutation_begin(GA_CONTEXT_ARG u, pair.index * 2u + 1u);
    lane_float first_pose[GA_POSE_SIZE];
    lane_float second_pose[GA_POSE_SIZE];
    for (uint t = 0u; t < GA_TRANSFORMS; ++t) {
        first_pose[t] = lanes_f(GA_TARGET(t));
        second_pose[t] = lanes_f(GA_TARGET(t));
    }
    lane_float first_sum = lanes_f(0.0f);
    lane_float second_sum = lanes_f(0.0f);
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
            first = ga_mutated(GA_CONTEXT_ARG u, i, first, first_mutation);
            second = ga_mutated(GA_CONTEXT_ARG u, i, second, second_mutation);
            GA_STORE_GENE(pair.first_child, i, first, pair.write_first);
            GA_STORE_GENE(pair.second_child, i, second, pair.write_second);
            float original = GA_TARGET(GA_TRANSFORMS + i);
            cost_step(GA_COST_KIND, first_pose[t], first, original, first_sum);
            cost_step(GA_COST_KIND, second_pose[t], second, original, second_sum);
        }
    }
    first_cost = cost_finish(GA_COST_KIND, first_sum, GA_GENES);
    second_cost = cost_finish(GA_COST_KIND, second_sum, GA_GENES);
}

// Initial candidate `candidate` of a population: its genes drawn in order from its own stream, written to `slot`
// where `store` holds (scoring rounds only cost them), and its cost.
KERNEL_FN lane_float ga_initial_candidate(GA_CONTEXT_PARAM GaUniforms u, lane_uint candidate, lane_uint slot,
                                          lane_mask store) {
    lane_float pose[GA_POSE_SIZE];
    for (uint t = 0u; t < GA_TRANSFORMS; ++t) pose[t] = lanes_f(GA_TARGET(t));
    lane_float sum = lanes_f(0.0f);
    PhiloxBlock words;
    for (uint g = 0u; g < GA_GENES; g += GA_TRANSFORMS) {
        for (uint t = 0u; t < GA_TRANSFORMS; ++t) {
            uint i = g + t;
            if (i % 4u == 0u) {
                words = philox_block(philox_counter(lanes_u(i / 4u), candidate, lanes_u(u.random_stream),
                                                    lanes_u(stream_tag(0u, PURPOSE_INITIAL_GENES))),
                                     u.key_x, u.key_y);
            }
            lane_float gene = philox_symmetric(philox_word(words, i % 4u), u.gene_range);
            GA_STORE_GENE(slot, i, gene, store);
            cost_step(GA_COST_KIND, pose[t], gene, GA_TARGET(GA_TRANSFORMS + i), sum);
        }
    }
    return cost_finish(GA_COST_KIND, sum, GA_GENES);
}

// The cost of the chromosome stored in `slot`.
KERNEL_FN lane_float ga_chromosome_cost(GA_CONTEXT_PARAM lane_uint slot) {
    lane_float pose[GA_POSE_SIZE];
    for (uint t = 0u; t < GA_TRANSFORMS; ++t) pose[t] = lanes_f(GA_TARGET(t));
    lane_float sum = lanes_f(0.0f);
    for (uint g = 0u; g < GA_GENES; g += GA_TRANSFORMS) {
        for (uint t = 0u; t < GA_TRANSFORMS; ++t) {
            cost_step(GA_COST_KIND, pose[t], GA_GENE(slot, g + t), GA_TARGET(GA_TRANSFORMS + g + t), sum);
        }
    }
    return cost_finish(GA_COST_KIND, sum, GA_GENES);
}

#endif
