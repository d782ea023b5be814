// `popengine inspect FILE.bvh`: what popengine sees in a walk before learning it: the joint tree and channels,
// frames and frame time, whether row 0 is a T-pose, each foot's heel strikes and the cycles they bound, and the
// cycle and channels learn/ga/ql would use. Plain text, or --json.
#include <cmath>
#include <iostream>
#include <string>

#include "commands.hpp"
#include "flags.hpp"
#include "json.hpp"
#include "../errors.hpp"
#include "../motion/bundled.hpp"
#include "../motion/bvh.hpp"
#include "../motion/gait.hpp"
#include "../printable.hpp"

namespace pe::cli {
namespace {

const char* const kRoles[] = {"pelvis forward", "pelvis vertical", "left hip flexion",
                              "right hip flexion", "left knee flexion", "right knee flexion"};

std::string channel_list(const motion::Joint& joint) {
    std::string text;
    for (motion::Channel channel : joint.channels) {
        if (!text.empty()) text += ' ';
        text += motion::channel_name(channel);
    }
    return text;
}

Json channel_names(const motion::Joint& joint) {
    Json names = Json::array();
    for (motion::Channel channel : joint.channels) names.push_back(std::string(motion::channel_name(channel)));
    return names;
}

int depth(const motion::Clip& clip, std::size_t joint) {
    int levels = 0;
    for (int j = clip.joints[joint].parent; j >= 0; j = clip.joints[j].parent) ++levels;
    return levels;
}

std::string axis_text(const glm::vec3& v) {
    std::string text = "(";
    for (int a = 0; a < 3; ++a) {
        if (a) text += ", ";
        motion::append_number(text, std::round(v[a] * 1000) / 1000);
    }
    return text + ")";
}

Json cycles_json(const std::vector<std::uint32_t>& strikes, const motion::GaitAnalysis& gait, double frame_time) {
    Json cycles = Json::array();
    for (std::size_t i = 0; i + 1 < strikes.size(); ++i)
        cycles.push_back({{"start_row", strikes[i]}, {"end_row", strikes[i + 1]},
                          {"seconds", (strikes[i + 1] - strikes[i]) * frame_time},
                          {"regular", gait.regular(double(strikes[i + 1]) - strikes[i])}});
    return cycles;
}

Json axis_json(const glm::vec3& v) { return {exact_float(v.x), exact_float(v.y), exact_float(v.z)}; }

Json inspection_json(const std::string& source, const motion::Clip& clip, const motion::GaitAnalysis& gait) {
    Json joints = Json::array();
    for (std::size_t j = 0; j < clip.joints.size(); ++j) {
        const motion::Joint& joint = clip.joints[j];
        if (joint.end_site) continue;
        joints.push_back({{"name", joint.name},
                          {"parent", joint.parent < 0 ? Json() : Json(clip.joints[joint.parent].name)},
                          {"channels", channel_names(joint)}});
    }
    Json mapping = Json::object();
    for (std::size_t i = 0; i < gait.channels.size(); ++i) mapping[kRoles[i]] = gait.channels[i];
    Json json;
    json["file"] = source;
    json["frames"] = clip.frame_count;
    json["frame_time"] = clip.frame_time;
    json["channels"] = clip.channel_count();
    json["joints"] = joints;
    json["t_pose_row_0"] = gait.t_pose_row_0;
    json["pelvis"] = clip.joints[gait.legs.pelvis].name;
    json["up"] = axis_json(gait.up);
    json["up_method"] = gait.up_method;
    json["forward"] = axis_json(gait.forward);
    json["forward_method"] = gait.forward_method;
    json["sagittal_plane_normal"] = axis_json(gait.lateral);
    json["heel_strikes"] = {{"left", gait.strikes.left}, {"right", gait.strikes.right}};
    json["median_stride_rows"] = gait.median_stride;
    json["cycles"] = {{"left", cycles_json(gait.strikes.left, gait, clip.frame_time)},
                      {"right", cycles_json(gait.strikes.right, gait, clip.frame_time)}};
    json["cycle"] = gait.cycle ? Json{{"start_row", gait.cycle->start_row}, {"end_row", gait.cycle->end_row},
                                      {"foot", gait.cycle->foot}}
                               : Json();
    json["mapping"] = mapping;
    json["warnings"] = gait.warnings;
    return json;
}

void print_strikes(const char* foot, const std::vector<std::uint32_t>& strikes, const motion::GaitAnalysis& gait,
                   double frame_time) {
    std::cout << "  " << foot << " heel strikes at rows:";
    for (std::uint32_t row : strikes) std::cout << " " << row;
    std::cout << (strikes.empty() ? " none" : "") << "\n";
    for (std::size_t i = 0; i + 1 < strikes.size(); ++i) {
        const std::uint32_t rows = strikes[i + 1] - strikes[i];
        std::cout << "    cycle " << strikes[i] << " to " << strikes[i + 1] << ": " << rows << " rows, "
                  << rows * frame_time << " s"
                  << (gait.regular(rows) ? "" : "  (irregular: not within 25% of the median stride; not used)") << "\n";
    }
}

void print_inspection(const std::string& source, const motion::Clip& clip, const motion::GaitAnalysis& gait) {
    std::cout << printable(source) << ": " << clip.frame_count << " rows (0 to " << clip.frame_count - 1 << ") of "
              << clip.channel_count() << " channels, frame time " << clip.frame_time << " s (" << 1 / clip.frame_time
              << " fps)\n"
              << "row 0: " << (gait.t_pose_row_0 ? "a T-pose, not motion (dropped)" : "motion (no T-pose)") << "\n"
              << "pelvis (the thighs' common ancestor): " << clip.joints[gait.legs.pelvis].name << "\n"
              << "up " << axis_text(gait.up) << ": " << gait.up_method << "\n"
              << "walking direction " << axis_text(gait.forward) << ": " << gait.forward_method << "\n"
              << "sagittal plane: up and the walking direction (its normal " << axis_text(gait.lateral) << ")\n"
              << "joints:\n";
    for (std::size_t j = 0; j < clip.joints.size(); ++j)
        if (!clip.joints[j].end_site)
            std::cout << std::string(2 + 2 * depth(clip, j), ' ') << printable(clip.joints[j].name) << "  ["
                      << channel_list(clip.joints[j]) << "]\n";
    std::cout << "gait (heel strike: the foot farthest ahead of the pelvis, Zeni et al. 2008):\n";
    print_strikes("left", gait.strikes.left, gait, clip.frame_time);
    print_strikes("right", gait.strikes.right, gait, clip.frame_time);
    std::cout << "  median stride: " << gait.median_stride << " rows\n";
    if (gait.cycle)
        std::cout << "cycle popengine would use: rows " << gait.cycle->start_row << " to " << gait.cycle->end_row << " ("
                  << gait.cycle->foot << " foot; --cycle-start " << gait.cycle->start_row << " --cycle-end "
                  << gait.cycle->end_row << ")\n";
    else
        std::cout << "cycle popengine would use: none found (give --cycle-start and --cycle-end)\n";
    std::cout << "channels popengine would use (--channels ";
    for (std::size_t i = 0; i < gait.channels.size(); ++i) std::cout << (i ? "," : "") << printable(gait.channels[i]);
    std::cout << "):\n";
    for (std::size_t i = 0; i < gait.channels.size(); ++i) std::cout << "  " << kRoles[i] << ": " << printable(gait.channels[i]) << "\n";
    for (const std::string& warning : gait.warnings) std::cout << "warning: " << printable(warning) << "\n";
    if (!gait.cycle)
        std::cout << "warning: no regular gait cycle found (a foot's two heel strikes within 25% of the median stride)\n";
}

}  // namespace

int run_inspect(int argc, char** argv) {
    Flags flags("inspect", "Shows a BVH walk as popengine reads it: joints, channels, frames, T-pose, heel strikes, "
                "cycles and the channel mapping learn would use. Usage: popengine inspect [FILE.bvh] [--json]",
                {{"json", Flag::Kind::toggle, "false", "print JSON instead of text"},
                 {"frames", Flag::Kind::integer, "25", "frames F the cycle would be resampled to", 1, 10000},
                 {"up", Flag::Kind::text, "", "the file's up axis (+x -x +y -y +z -z; default: found from the motion)"}});
    // The file is the one word that is not a flag: popengine inspect walk.bvh --json.
    const bool file_given = argc > 2 && argv[2][0] != '-';
    flags.parse(argc, argv, file_given ? 3 : 2);
    if (flags.help_requested()) {
        std::cout << flags.help();
        return 0;
    }
    const std::string source = file_given ? argv[2] : motion::kBundledWalkName;
    const motion::Clip clip = file_given ? motion::read_bvh_file(source) : motion::bundled_walk();
    motion::GaitAnalysis gait;
    try {
        const std::optional<glm::vec3> up =
            flags.given("up") ? std::optional(motion::parse_axis(flags.text("up"), "--up")) : std::nullopt;
        gait = motion::analyse_gait(clip, std::uint32_t(flags.integer("frames")), up);
    } catch (const InputError& error) {
        throw InputError(source + ": " + error.what());
    }
    if (flags.toggle("json"))
        write_json(std::cout, inspection_json(source, clip, gait));
    else
        print_inspection(source, clip, gait);
    return 0;
}

}  // namespace pe::cli
