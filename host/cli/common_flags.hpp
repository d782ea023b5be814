// Flags several commands share: where the reference motion comes from, and which backend runs the work.
#pragma once
#include <memory>
#include <optional>
#include <vector>

#include "../backend.hpp"
#include "flags.hpp"
#include "json.hpp"
#include "output_paths.hpp"
#include "../motion/bvh.hpp"
#include "../motion/gait.hpp"
#include "../motion/reference.hpp"

namespace pe::cli {

std::vector<Flag> reference_flags();
std::vector<Flag> backend_flags();

// The reference's source clip (--bvh, else the bundled walk) and the spec cut from it: the channels and cycle
// rows as given, else as analyse_gait finds them.
struct LoadedReference {
    motion::Clip clip;
    motion::ReferenceSpec spec;
    motion::Reference reference;
    std::string source;   // the file name, for the summary
    std::optional<motion::GaitAnalysis> gait;   // absent for a CSV, or where everything was given and it failed
    std::string cycle_method;      // "given" or how it was detected
    std::string channels_method;   // "given" or "detected"
};
LoadedReference load_reference(const Flags& flags);
// The cycle rows, how they and the channels were chosen, the T-pose and the heel strikes, for a result file;
// null for a CSV reference.
nlohmann::ordered_json cycle_json(const LoadedReference& loaded);
// The files load_reference reads (--bvh, --reference-csv) as given, for comparing with the outputs.
std::vector<outputs::NamedPath> reference_inputs(const Flags& flags);

std::unique_ptr<Backend> backend_from(const Flags& flags);

// Splits "a,b,c" on commas.
std::vector<std::string> split_list(const std::string& text);

template <typename... Tables>
std::vector<Flag> join_flags(Tables... tables) {
    std::vector<Flag> all;
    (all.insert(all.end(), tables.begin(), tables.end()), ...);
    return all;
}

}  // namespace pe::cli
