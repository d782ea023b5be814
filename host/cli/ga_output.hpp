// How GA results are shown and stored: the paper's table layout on a terminal, everything in JSON.
#pragma once
#include <ostream>
#include <string>

#include "cli/flags.hpp"
#include "cli/json.hpp"
#include "ga/ga.hpp"

namespace pe::cli {

// The ga command's flags, also used by the main job; the config they describe (validated).
std::vector<Flag> ga_config_flags();
ga::Config ga_config_from(const Flags& flags);

void print_ga_table(std::ostream& out, const ga::Config& config, const ga::Result& result, const std::string& device);
// `cycle`: the gait cycle learned and how it was found (cycle_json in cli/common_flags.hpp).
void write_ga_json(const std::string& path, const ga::Config& config, const ga::Result& result,
                   const std::string& reference_source, const Json& cycle, const std::string& device);

}  // namespace pe::cli
