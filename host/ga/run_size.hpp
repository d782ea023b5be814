// What a GA run's size must stay within, checked before anything of that size is allocated: the indices and
// counters the kernels keep in 32 bits, and the memory the batch and the initial candidates take.
#pragma once
#include <cstdint>

#include "../backend.hpp"
#include "ga.hpp"
#include "problem.hpp"
#include "../motion/reference.hpp"

namespace pe::ga {

// Every population's random stream named in 32 bits (InputError), and the genes, costs and targets of the walk's
// batch, or a problem's, within the backend's memory (ResourceError); create_batch then checks the whole batch.
void check_walk_fits(const Backend& backend, const motion::Reference& reference, const Config& config);
void check_problem_fits(const Backend& backend, const Problem& problem, const Config& config);

// The initial population's candidate keys (P x oversample x N x 8 bytes) and the costs beside them within host
// memory (ResourceError). The checks above make it for a new run before the batch is made; the engine again
// after, where the batch took host memory (the CPU backend).
void check_candidates_fit(std::uint64_t populations, std::uint32_t chromosomes, std::uint32_t oversample);

}  // namespace pe::ga
