#include "cli/common_flags.hpp"

#include <iostream>
#include <sstream>

#include "errors.hpp"
#include "motion/bundled.hpp"

namespace pe::cli {

std::vector<Flag> reference_flags() {
    using Kind = Flag::Kind;
    const motion::ReferenceSpec defaults;
    std::string channels;
    for (const std::string& c : defaults.channels) channels += (channels.empty() ? "" : ",") + c;
    return {
        {"bvh", Kind::text, "", "motion capture to learn from (default: the bundled CMU walk 07_01)"},
        {"reference-csv", Kind::text, "", "a reference in popengine's CSV format instead of a BVH"},
        {"channels", Kind::text, channels, "the learnable transformations, Joint.Channel, comma-separated"},
        {"cycle-start", Kind::real, "55", "first MOTION row of the gait cycle (row 0 = the CMU T-pose)", 0, 1e7},
        {"cycle-end", Kind::real, "186", "MOTION row where the next cycle starts", 0, 1e7},
        {"frames", Kind::integer, "25", "frames F the cycle is resampled to", 1, 10000},
    };
}

std::vector<Flag> backend_flags() {
    using Kind = Flag::Kind;
    return {
        {"backend", Kind::choice, "auto", "where the kernels run (auto: Vulkan if a device exists, else CPU)", 0, 0,
         {"auto", "cpu", "vulkan"}},
        {"device", Kind::integer, "", "Vulkan device index (see popengine devices); default the best", 0, 1000},
    };
}

std::vector<std::string> split_list(const std::string& text) {
    std::vector<std::string> items;
    std::stringstream in(text);
    for (std::string item; std::getline(in, item, ',');) {
        if (!item.empty()) items.push_back(item);
    }
    return items;
}

LoadedReference load_reference(const Flags& flags) {
    LoadedReference loaded;
    if (flags.given("reference-csv")) {
        if (flags.given("bvh")) throw InputError("give --bvh or --reference-csv, not both");
        loaded.source = flags.text("reference-csv");
        loaded.reference = motion::read_reference_csv_file(loaded.source);
        return loaded;
    }
    loaded.source = flags.given("bvh") ? flags.text("bvh") : motion::kBundledWalkName;
    loaded.clip = flags.given("bvh") ? motion::read_bvh_file(flags.text("bvh")) : motion::bundled_walk();
    loaded.spec.channels = split_list(flags.text("channels"));
    loaded.spec.cycle_start_row = flags.real("cycle-start");
    loaded.spec.cycle_end_row = flags.real("cycle-end");
    loaded.spec.frames = std::uint32_t(flags.integer("frames"));
    if (!(loaded.spec.cycle_end_row > loaded.spec.cycle_start_row)) {
        throw InputError("--cycle-end must come after --cycle-start");
    }
    loaded.reference = motion::extract_reference(loaded.clip, loaded.spec);
    return loaded;
}

std::vector<outputs::NamedPath> reference_inputs(const Flags& flags) {
    std::vector<outputs::NamedPath> inputs;
    for (const char* flag : {"bvh", "reference-csv"})
        if (flags.given(flag)) inputs.push_back({std::string("--") + flag, flags.text(flag)});
    return inputs;
}

std::unique_ptr<Backend> backend_from(const Flags& flags) {
    BackendOptions options;
    options.choice = parse_backend_choice(flags.text("backend"));
    if (flags.given("device")) options.device_index = std::uint32_t(flags.integer("device"));
    return make_backend(options, std::cerr);
}

}  // namespace pe::cli
