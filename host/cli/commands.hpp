#pragma once
#include <vector>

#include "flags.hpp"

namespace pe::cli {

// Each returns the process exit code; bad flags throw InputError (exit 2).
int run_devices(int argc, char** argv);
int run_demo(int argc, char** argv);
int run_ql(int argc, char** argv);
int run_ga(int argc, char** argv);
int run_learn(int argc, char** argv);
int run_inspect(int argc, char** argv);

// popengine learn's flag table, for the Python module's keywords.
std::vector<Flag> learn_command_flags();

}  // namespace pe::cli
