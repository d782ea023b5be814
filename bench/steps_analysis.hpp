// Why a mating needs the steps it does in the paper's Table 2 (clustered): the table's run repeated with one
// factor changed at a time (the chaining, AC, the mutation rate), and each trial's steps taken apart from its
// clusters' cost curves.
#pragma once
#include <cstdint>
#include <ostream>

#include "backend.hpp"
#include "motion/reference.hpp"

namespace pe::bench {

// Writes the section "Table 2's steps taken apart" (markdown) to `md`; runs on `backend`, `trials` trials a setting.
void write_steps_analysis(std::ostream& md, Backend& backend, const motion::Reference& reference, std::uint32_t trials);

}  // namespace pe::bench
