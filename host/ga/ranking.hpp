// Ranking a population's chromosomes by cost, the host's share of every generation: rank keys (a cost's bits made
// to ascend with it, the slot in the low word), their radix sort, and the orders and best islands built on them.
// Both backends and every run order alike, since ties are broken by slot.
#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "../backend.hpp"
#include "checkpoint.hpp"

namespace pe {
class ThreadPool;
}

namespace pe::ga {

// Sorts [first, last) ascending, as std::sort does.
void radix_sort(std::uint64_t* first, std::uint64_t* last);

// The rank order as one integer per chromosome: negative costs flipped whole, the others above them, -0 counted
// as +0, a NaN last; the slot breaks ties.
std::uint64_t rank_key(float cost, std::uint32_t slot);

// Sorts `keys` in parts on every thread of `pool` (where given and worth it), then merges the parts.
void sort_keys(std::vector<std::uint64_t>& keys, ThreadPool* pool);

// state.order = the slots by cost, best first.
void rank(PopulationState& state, ThreadPool* pool);

// rank() after a generation, cheaper: only the slots after the `kept` survivors took new costs.
void rank_children(PopulationState& state, std::uint32_t kept, ThreadPool* pool);

// Runs work(p, pool) for every population p < count: populations spread over the threads, or, where they are
// fewer than the threads, one after another with the threads handed to each.
void for_each_population(ThreadPool& threads, std::size_t count, const std::function<void(std::size_t, ThreadPool*)>& work);

// Each problem's (setting, trial, cluster) best island by its current costs (`islands` consecutive populations a
// problem): the population that stands for it in the results and in the walk's learned chaining.
std::vector<std::uint32_t> best_islands(const std::vector<PopulationState>& states, std::uint32_t islands);

// The best chromosome of every problem's best island, [problem][gene].
std::vector<float> best_chromosomes(Backend& backend, const Batch& batch, const std::vector<PopulationState>& states,
                                    std::uint32_t islands);

// The best N of oversample x N candidates of every population: chosen[p * N + c] names slot c's candidate.
std::vector<std::uint32_t> choose_initial_candidates(Backend& backend, Batch& batch, std::uint32_t oversample);

}  // namespace pe::ga
