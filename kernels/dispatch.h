// What the host hands each shader besides its buffers: the push-constant blocks and the records an indirect
// dispatch reads, declared once for the shaders (which wrap each in their block) and the host (host/kernel_math.hpp).
// Push constants and storage buffers are laid out std430: scalars packed in order, a uvec2 on 8 bytes, which the
// host's static_asserts check where its own layout could differ (host/backends/shaders.hpp, vulkan_ql.cpp).
#ifndef POPENGINE_KERNELS_DISPATCH_H
#define POPENGINE_KERNELS_DISPATCH_H
#include "common.h"

// cost.comp, ga_init.comp and ga_migrate.comp: one invocation per slot (per move); philox_fill.comp: per block.
const uint SLOT_WORKGROUP_SIZE = 64u;

// cost.comp: the cost of every chromosome of a run of the bound tiles.
struct CostPush {
    uint first_tile;            // global index of the first tile bound: names the populations
    uint tiles_per_population;
    uint chromosomes;           // per population; lanes past it are padding
    uint begin_tile;            // the bound tiles costed, [begin_tile, end_tile)
    uint end_tile;
};

// philox_fill.comp: blocks for counters (first + i, stream_a, stream_b, stream_c).
struct PhiloxPush {
    uint key_low;
    uint key_high;
    uint first;
    uint stream_a;
    uint stream_b;
    uint stream_c;
    uint blocks;
};

// ga_init.comp: a round of initial candidates of the bound tiles.
struct GaInitPush {
    uint first_tile;
    uint tiles_per_population;
    uint chromosomes;
    uint round;
    uint key_low;
    uint key_high;
    uint tiles;                 // bound
};

// ga_breed.comp, which reaches genes and costs through their buffers' addresses (low word first).
struct GaBreedPush {
    uvec2 genes;                // the address of the segment's genes
    uvec2 costs;                // the address of its first slot's cost
    uint first_tile;            // the segment's
    uint tiles_per_population;
    uint key_low;
    uint key_high;
};

// ga_breed.comp's Dispatch record, written by the host each generation; the first three words are the indirect
// dispatch's workgroup counts, so the recorded command buffer is submitted unchanged generation after generation.
// The pairs are records first_pair .. first_pair + pair_count - 1 (a breed's second half follows its first in the
// same records).
struct GaBreedDispatch {
    uint workgroups[3];
    uint pair_count;
    uint generation;
    uint first_pair;
};

// ga_migrate.comp's Dispatch record: the workgroup counts, then the moves of the chunk.
struct GaMigrateDispatch {
    uint workgroups[3];
    uint move_count;
};

// ql.comp: QlPush::flags. A run given no tables starts from Q = 0: dispatches with this flag only zero rows
// [first_frame, end_frame).
const uint QL_ZERO_ROWS = 1u;

// ql.comp: a slice of a Q-learning run for one chunk of characters. It runs the positions (step, frame) from
// (first_step, first_frame) up to (end_step, end_frame) of one iteration: steps 0..steps-1 are its episodes, step
// `steps` its greedy roll-out, whose end, (steps + 1, 0), records the policy and its error.
struct QlPush {
    uint key_low;
    uint key_high;
    uint first_character;   // of this chunk in the batch: names the random streams
    uint characters;        // in this chunk
    uint iteration;
    uint steps;             // episodes per iteration
    uint first_step;        // where this slice starts and ends within the iteration
    uint first_frame;
    uint end_step;
    uint end_frame;
    float alpha;
    float gamma;
    float lambda;
    float epsilon;          // of this iteration (kernels/ql.h: ql_epsilon, on the host)
    uint flags;
    uint trace_reach;       // kernels/ql.h: ql_trace_reach
    uint first_iteration;   // of this run's call: errors hold its iterations only
};

#endif
