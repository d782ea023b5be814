// The walk as the GA's problem: the targets its layout measures chromosomes against, its genes' ranges, and its
// hook (ga/problem_hook.hpp), which moves the clustered walk's bases by learned chaining (engine.hpp's chain())
// and follows the trials' motion error.
#pragma once
#include "../backend.hpp"
#include "ga.hpp"
#include "problem_hook.hpp"
#include "../motion/reference.hpp"

namespace pe::ga {

// Validates the config and reference (InputError naming the problem) and checks that the walk's batch fits the
// backend (ga/run_size.hpp).
Definition walk_definition(const Backend& backend, const motion::Reference& reference, const Config& config);

}  // namespace pe::ga
