// Other skeleton conventions made from the bundled CMU walk, each an exact re-expression of the same motion, so
// what popengine finds on them can be checked against what it finds on the walk itself.
#pragma once
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <functional>
#include <string>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/mat4x4.hpp>

#include "motion/bvh.hpp"

namespace pe::test {

using pe::motion::Channel;
using pe::motion::Clip;

inline const Clip& bundled_walk_file() {
    static const Clip clip = pe::motion::read_bvh_file(std::string(POPENGINE_DATA_DIR) + "/cmu_07_01_walk.bvh");
    return clip;
}

inline Clip renamed(Clip clip, const std::function<std::string(const std::string&)>& name_of) {
    for (pe::motion::Joint& joint : clip.joints)
        if (!joint.end_site) joint.name = name_of(joint.name);
    return clip;
}

inline std::string mixamo_name(const std::string& name) { return "mixamorig:" + name; }

// LeftUpLeg -> UpperLeg_L, LeftLeg -> LowerLeg_L, LeftFoot -> Foot_L (likewise Right); other joints as they are.
inline std::string upper_leg_name(const std::string& name) {
    for (const auto& [side, suffix] : {std::pair{"Left", "_L"}, std::pair{"Right", "_R"}}) {
        if (name == std::string(side) + "UpLeg") return std::string("UpperLeg") + suffix;
        if (name == std::string(side) + "Leg") return std::string("LowerLeg") + suffix;
        if (name == std::string(side) + "Foot") return std::string("Foot") + suffix;
    }
    return name;
}

inline Clip without_row_0(Clip clip) {
    clip.motion.erase(clip.motion.begin(), clip.motion.begin() + clip.channel_count());
    --clip.frame_count;
    return clip;
}

// Every joint below the root gets X/Y/Zposition channels holding its offset (the bone, as a position channel
// holds it) before its own.
inline Clip six_channels_per_joint(const Clip& clip) {
    Clip result = clip;
    result.motion.clear();
    for (std::size_t j = 1; j < result.joints.size(); ++j)
        if (!result.joints[j].end_site)
            result.joints[j].channels.insert(result.joints[j].channels.begin(),
                                             {Channel::Xposition, Channel::Yposition, Channel::Zposition});
    const std::uint32_t width = clip.channel_count();
    for (std::uint32_t row = 0; row < clip.frame_count; ++row) {
        std::uint32_t column = 0;
        for (std::size_t j = 0; j < clip.joints.size(); ++j) {
            const glm::vec3 offset = clip.joints[j].offset;   // a position channel holds the joint's place, as Bandai-Namco's do
            if (j > 0 && !clip.joints[j].end_site) result.motion.insert(result.motion.end(), {offset.x, offset.y, offset.z});
            for (std::size_t c = 0; c < clip.joints[j].channels.size(); ++c)
                result.motion.push_back(clip.motion[std::size_t(row) * width + column++]);
        }
    }
    return result;
}

// The world relabelled x' = z, y' = x, z' = y (a rotation, so the motion is the same): Z is up, the walk goes
// along +X, and a rotation about the old X (hip and knee flexion) is one about the new Y, with the same angle.
inline Clip z_up(Clip clip) {
    for (pe::motion::Joint& joint : clip.joints) {
        const glm::vec3 o = joint.offset;
        joint.offset = {o.z, o.x, o.y};
        for (Channel& channel : joint.channels) {
            const int base = channel >= Channel::Xrotation ? 3 : 0;
            const int axis = int(channel) - base;
            channel = Channel(base + (axis + 1) % 3);   // X -> Y, Y -> Z, Z -> X
        }
    }
    return clip;
}

// The Zrotation Yrotation Xrotation angles (z, y, x) of `joint` written as (z + 180, 180 - y, x + 180), wrapped to
// [-180, 180): the same rotation (Rz(180) Ry(180 - y) Rx(180) = Ry(y)), but x crosses +-180 wherever the joint
// swings through 0 and y wherever its twist changes sign.
inline Clip across_180(Clip clip, const std::string& joint) {
    const int z = clip.channel_index(joint, "Zrotation");
    const int y = clip.channel_index(joint, "Yrotation");
    const int x = clip.channel_index(joint, "Xrotation");
    const auto wrap = [](float degrees) { return degrees - 360.0f * std::floor((degrees + 180.0f) / 360.0f); };
    const std::uint32_t width = clip.channel_count();
    for (std::uint32_t row = 0; row < clip.frame_count; ++row) {
        float* values = clip.motion.data() + std::size_t(row) * width;
        values[z] = wrap(values[z] + 180.0f);
        values[y] = wrap(180.0f - values[y]);
        values[x] = wrap(values[x] + 180.0f);
    }
    return clip;
}

// Every joint's Zrotation Yrotation Xrotation angles re-expressed as Xrotation Yrotation Zrotation (the same
// rotation matrix Rz Ry Rx = Rx(a) Ry(b) Rz(c), decomposed from its elements), the channels reordered to match.
inline Clip xyz_order(const Clip& clip) {
    Clip result = clip;
    const std::uint32_t width = clip.channel_count();
    std::uint32_t first = 0;
    for (pe::motion::Joint& joint : result.joints) {
        const std::size_t count = joint.channels.size();
        if (count >= 3 && joint.channels[count - 3] == Channel::Zrotation && joint.channels[count - 2] == Channel::Yrotation &&
            joint.channels[count - 1] == Channel::Xrotation) {
            const std::uint32_t z = first + std::uint32_t(count) - 3;
            for (std::uint32_t row = 0; row < clip.frame_count; ++row) {
                float* values = result.motion.data() + std::size_t(row) * width;
                glm::mat4 m(1.0f);
                m = glm::rotate(m, glm::radians(values[z]), {0, 0, 1});
                m = glm::rotate(m, glm::radians(values[z + 1]), {0, 1, 0});
                m = glm::rotate(m, glm::radians(values[z + 2]), {1, 0, 0});
                // Rx(a) Ry(b) Rz(c): row 0 column 2 is sin b, (row 1, row 2) of column 2 give a, row 0 of columns 0-1 give c.
                values[z] = glm::degrees(std::atan2(-m[2][1], m[2][2]));
                values[z + 1] = glm::degrees(std::asin(std::clamp(m[2][0], -1.0f, 1.0f)));
                values[z + 2] = glm::degrees(std::atan2(-m[1][0], m[0][0]));
            }
            joint.channels[count - 3] = Channel::Xrotation;
            joint.channels[count - 1] = Channel::Zrotation;
        }
        first += std::uint32_t(count);
    }
    return result;
}

// The first skeleton drawn in an SVG picture (its first <g> of <line>s): its height over its width on the page.
// A walker seen from the side is taller than wide; one lying on its side, or seen along the walk, is not.
inline double first_skeleton_aspect(const std::filesystem::path& svg_file) {
    std::ifstream in(svg_file);
    const std::string svg((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::size_t begin = svg.find("<g "), end = svg.find("</g>", begin);
    double low[2] = {1e30, 1e30}, high[2] = {-1e30, -1e30};
    for (std::size_t at = svg.find("<line ", begin); at < end; at = svg.find("<line ", at + 1))
        for (const char* name : {" x1=\"", " y1=\"", " x2=\"", " y2=\""}) {
            const double value = std::stod(svg.substr(svg.find(name, at) + 5));
            const int axis = name[1] == 'x' ? 0 : 1;
            low[axis] = std::min(low[axis], value);
            high[axis] = std::max(high[axis], value);
        }
    return (high[1] - low[1]) / (high[0] - low[0]);
}

}  // namespace pe::test
