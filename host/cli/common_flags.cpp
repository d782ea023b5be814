#include "common_flags.hpp"

#include <cmath>
#include <iostream>
#include <sstream>

#include "../errors.hpp"
#include "../motion/bundled.hpp"

namespace pe::cli {

std::vector<Flag> reference_flags() {
    using Kind = Flag::Kind;
    return {
        {"bvh", Kind::text, "", "motion capture to learn from (default: the bundled CMU walk 07_01)"},
        {"reference-csv", Kind::text, "", "a reference in popengine's CSV format instead of a BVH"},
        {"channels", Kind::text, "", "the learnable transformations, Joint.Channel, comma-separated (default: found "
                                     "from the skeleton and the motion; popengine inspect shows them)"},
        {"cycle-start", Kind::real, "", "first MOTION row of the gait cycle, counted from 0 (default: a heel strike "
                                        "found from the foot kinematics; the bundled walk's is 55)", 0, 1e7},
        {"cycle-end", Kind::real, "", "MOTION row where the next cycle starts (default: the same foot's next heel strike)", 0, 1e7},
        {"frames", Kind::integer, "25", "frames F the cycle is resampled to", 1, 10000},
        {"up", Kind::text, "", "the BVH's up axis (+x -x +y -y +z -z; default: found from the motion, as inspect shows)"},
    };
}

std::vector<Flag> backend_flags() {
    using Kind = Flag::Kind;
    return {
        {"backend", Kind::choice, "auto", "where the kernels run (auto: Vulkan where a GPU exists, else CPU)", 0, 0,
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

namespace {

// Given cycle rows far from one stride (heel strike to the same foot's next) are learnable but rarely meant.
void warn_unless_one_stride(const LoadedReference& loaded) {
    const double stride = loaded.gait ? motion::median_stride_rows(loaded.gait->strikes) : 0;
    const double length = loaded.spec.cycle_end_row - loaded.spec.cycle_start_row;
    if (stride == 0 || std::abs(length / stride - 1) <= 0.2) return;
    std::cerr << "popengine: warning: the cycle rows span " << length << " rows, but a stride of this walk (heel strike "
              << "to the same foot's next) is about " << stride << " rows; popengine inspect shows the heel strikes\n";
}

// A channel that never moves has nothing to learn, and its closing step has no scale: a given one is refused.
void refuse_constant_channels(const LoadedReference& loaded) {
    for (const std::string& channel : loaded.spec.channels) {
        std::optional<float> value;
        try {
            value = motion::constant_value(loaded.clip, channel, loaded.spec.drop_first_row ? 1 : 0);
        } catch (const InputError&) {
            continue;   // a missing channel: extract_reference names it
        }
        if (!value) continue;
        std::string text;
        motion::append_number(text, *value);
        throw InputError(loaded.source + ": --channels " + channel + " is " + text + " on every motion row: nothing "
                         "to learn (popengine inspect shows the channels that move the pelvis)");
    }
}

void choose_cycle(LoadedReference& loaded, const Flags& flags) {
    if (flags.given("cycle-start") != flags.given("cycle-end"))
        throw InputError("give --cycle-start and --cycle-end together, or neither (the cycle is then found from the heel strikes)");
    if (flags.given("cycle-start")) {
        loaded.spec.cycle_start_row = flags.real("cycle-start");
        loaded.spec.cycle_end_row = flags.real("cycle-end");
        if (!(loaded.spec.cycle_end_row > loaded.spec.cycle_start_row))
            throw InputError("--cycle-end must come after --cycle-start");
        loaded.cycle_method = "given";
        warn_unless_one_stride(loaded);
        return;
    }
    if (!loaded.gait->cycle)
        throw InputError(loaded.source + ": no regular gait cycle found (a foot needs two heel strikes within 25% of "
                         "the median stride); give --cycle-start and --cycle-end (popengine inspect shows what was found)");
    const motion::Cycle& cycle = *loaded.gait->cycle;
    loaded.spec.cycle_start_row = cycle.start_row;
    loaded.spec.cycle_end_row = cycle.end_row;
    loaded.cycle_method = "detected: " + cycle.foot + " heel strike to the next, the foot farthest ahead of the pelvis "
                          "along the walking direction (Zeni et al. 2008)";
}

}  // namespace

LoadedReference load_reference(const Flags& flags) {
    LoadedReference loaded;
    if (flags.given("reference-csv")) {
        if (flags.given("bvh")) throw InputError("give --bvh or --reference-csv, not both");
        loaded.source = flags.text("reference-csv");
        loaded.reference = motion::read_reference_csv_file(loaded.source);
        motion::unwrap_rotations(loaded.reference);
        return loaded;
    }
    loaded.source = flags.given("bvh") ? flags.text("bvh") : motion::kBundledWalkName;
    loaded.clip = flags.given("bvh") ? motion::read_bvh_file(flags.text("bvh")) : motion::bundled_walk();
    loaded.spec.frames = std::uint32_t(flags.integer("frames"));
    const bool everything_given = flags.given("channels") && flags.given("cycle-start");
    try {
        const std::optional<glm::vec3> up =
            flags.given("up") ? std::optional(motion::parse_axis(flags.text("up"), "--up")) : std::nullopt;
        loaded.gait = motion::analyse_gait(loaded.clip, loaded.spec.frames, up);
    } catch (const InputError& error) {
        if (!everything_given) throw InputError(loaded.source + ": " + error.what());
    }
    // Row 0 is dropped only where it is seen to be a T-pose; not analysable, it counts as motion.
    loaded.spec.drop_first_row = loaded.gait && loaded.gait->t_pose_row_0;
    loaded.channels_method = flags.given("channels") ? "given" : "detected";
    loaded.spec.channels = flags.given("channels") ? split_list(flags.text("channels")) : loaded.gait->channels;
    if (flags.given("channels")) refuse_constant_channels(loaded);
    choose_cycle(loaded, flags);
    if (loaded.gait && !flags.given("channels"))
        for (const std::string& warning : loaded.gait->warnings) std::cerr << "popengine: warning: " << warning << "\n";
    loaded.reference = motion::extract_reference(loaded.clip, loaded.spec);
    return loaded;
}

Json cycle_json(const LoadedReference& loaded) {
    if (loaded.clip.joints.empty()) return Json();
    Json cycle = {{"start_row", loaded.spec.cycle_start_row}, {"end_row", loaded.spec.cycle_end_row},
                  {"method", loaded.cycle_method}, {"t_pose_row_0", loaded.spec.drop_first_row},
                  {"channels_method", loaded.channels_method}};
    if (loaded.gait) cycle["heel_strikes"] = {{"left", loaded.gait->strikes.left}, {"right", loaded.gait->strikes.right}};
    return cycle;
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
