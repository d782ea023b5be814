#include "gait.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>

#include <glm/geometric.hpp>

#include "../errors.hpp"
#include "kinematics.hpp"

namespace pe::motion {

namespace {

enum class Side { none, left, right };

// The part of a name after any namespace ("mixamorig:LeftUpLeg" -> "LeftUpLeg").
std::string base_name(const std::string& name) {
    const std::size_t colon = name.find_last_of(":|");
    return colon == std::string::npos ? name : name.substr(colon + 1);
}

std::string lowercase(std::string text) {
    for (char& c : text) c = char(std::tolower(static_cast<unsigned char>(c)));
    return text;
}

bool starts_with(const std::string& text, const std::string& prefix) { return text.rfind(prefix, 0) == 0; }
bool ends_with(const std::string& text, const std::string& suffix) {
    return text.size() >= suffix.size() && text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Left, L_, _L, .L, -L, a leading capital L before another capital (CMU's LHipJoint); likewise right.
Side side_of(const std::string& name) {
    const std::string base = base_name(name);
    const std::string lower = lowercase(base);
    for (const auto& [side, word, letter] : {std::tuple{Side::left, "left", 'l'}, std::tuple{Side::right, "right", 'r'}}) {
        if (starts_with(lower, word) || ends_with(lower, word)) return side;
        for (const char* separator : {"_", ".", "-", " "}) {
            if (starts_with(lower, std::string(1, letter) + separator)) return side;
            if (ends_with(lower, separator + std::string(1, letter))) return side;
        }
        if (base.size() > 1 && std::tolower(base[0]) == letter && std::isupper(base[0]) && std::isupper(base[1])) return side;
    }
    return Side::none;
}

// How well a name says "thigh": 0 best, -1 not at all. CMU's LHipJoint (a hip, ranked below LeftUpLeg) is a
// thigh only where no better name exists.
int thigh_rank(const std::string& name) {
    std::string letters;
    for (char c : lowercase(base_name(name)))
        if (std::isalpha(static_cast<unsigned char>(c))) letters += c;
    const char* parts[] = {"upleg", "upperleg", "thigh", "hip"};
    for (int rank = 0; rank < 4; ++rank)
        if (letters.find(parts[rank]) != std::string::npos) return rank;
    return -1;
}

// The first child of `joint` (a joint before an End Site), or -1.
int first_child(const Clip& clip, int joint) {
    int site = -1;
    for (std::size_t j = std::size_t(joint) + 1; j < clip.joints.size(); ++j) {
        if (clip.joints[j].parent != joint) continue;
        if (!clip.joints[j].end_site) return int(j);
        if (site < 0) site = int(j);
    }
    return site;
}

Leg find_leg(const Clip& clip, Side side) {
    Leg leg;
    int best_rank = 99;
    for (std::size_t j = 1; j < clip.joints.size(); ++j) {
        const Joint& joint = clip.joints[j];
        if (joint.end_site || side_of(joint.name) != side) continue;
        const int rank = thigh_rank(joint.name);
        const int lower = first_child(clip, int(j));
        const int foot = lower >= 0 ? first_child(clip, lower) : -1;
        if (rank < 0 || rank >= best_rank || foot < 0 || clip.joints[lower].end_site) continue;
        best_rank = rank;
        leg = {int(j), lower, foot};
    }
    return leg;
}

// The closest joint both chains hang from (the ROOT at worst).
int common_ancestor(const Clip& clip, int a, int b) {
    for (int above_a = clip.joints[a].parent; above_a >= 0; above_a = clip.joints[above_a].parent)
        for (int above_b = clip.joints[b].parent; above_b >= 0; above_b = clip.joints[above_b].parent)
            if (above_a == above_b) return above_a;
    return 0;
}

std::vector<std::uint32_t> first_columns(const Clip& clip) {
    std::vector<std::uint32_t> first(clip.joints.size());
    std::uint32_t column = 0;
    for (std::size_t j = 0; j < clip.joints.size(); ++j) {
        first[j] = column;
        column += std::uint32_t(clip.joints[j].channels.size());
    }
    return first;
}

glm::vec3 axis_vector(int axis) {
    glm::vec3 v(0.0f);
    v[axis] = 1.0f;
    return v;
}

int dominant_axis(const glm::vec3& v) {
    const glm::vec3 a = glm::abs(v);
    return a.x >= a.y && a.x >= a.z ? 0 : (a.y >= a.z ? 1 : 2);
}

float leg_length(const Clip& clip, const Leg& leg) {
    return glm::length(clip.joints[leg.lower].offset) + glm::length(clip.joints[leg.foot].offset);
}

glm::vec3 horizontal(const glm::vec3& v, const glm::vec3& up) { return v - glm::dot(v, up) * up; }

using Poses = std::vector<std::vector<glm::vec3>>;   // joint_positions of every row

std::string vector_text(const glm::vec3& v) {
    static const char* const names[] = {"X", "Y", "Z"};
    const int axis = dominant_axis(v);
    return std::string(v[axis] < 0 ? "-" : "+") + names[axis];
}

std::string number_text(double value) {
    std::string text;
    append_number(text, std::round(value * 100) / 100);
    return text;
}

// Up is the file axis along which the pelvis sits above the midpoint of the feet, on average over the motion.
glm::vec3 up_from_motion(const Poses& poses, const Legs& legs, std::uint32_t first_row, std::string& method) {
    glm::vec3 above(0.0f);
    for (std::size_t r = first_row; r < poses.size(); ++r)
        above += poses[r][legs.pelvis] - 0.5f * (poses[r][legs.left.foot] + poses[r][legs.right.foot]);
    above /= float(poses.size() - first_row);
    const int axis = dominant_axis(above);
    const glm::vec3 up = axis_vector(axis) * (above[axis] < 0 ? -1.0f : 1.0f);
    method = "from the motion: the pelvis sits " + number_text(std::abs(above[axis])) + " units above the feet along " +
             vector_text(up) + " on average over the motion rows";
    return up;
}

// The pelvis's travel from the first to the last motion row; for a walk in place, its facing (left to right
// thigh, turned about up), averaged over the motion.
glm::vec3 forward_from_motion(const Poses& poses, const Clip& clip, const Legs& legs, const glm::vec3& up,
                              std::uint32_t first_row, std::string& method) {
    const glm::vec3 travel = horizontal(poses.back()[legs.pelvis] - poses[first_row][legs.pelvis], up);
    if (glm::length(travel) > 0.5f * leg_length(clip, legs.left)) {
        method = "from the motion: the pelvis travels " + number_text(glm::length(travel)) + " units horizontally";
        return glm::normalize(travel);
    }
    glm::vec3 facing(0.0f);
    for (std::size_t r = first_row; r < poses.size(); ++r)
        facing += glm::cross(poses[r][legs.left.upper] - poses[r][legs.right.upper], up);
    facing = horizontal(facing, up);
    method = "from the motion: a walk in place (the pelvis travels less than half a leg), its facing";
    return glm::length(facing) > 0 ? glm::normalize(facing) : glm::vec3(0, 0, 1);
}

// The largest move of any joint, relative to the pelvis, from row r to row r + 1.
float pose_jump(const std::vector<glm::vec3>& a, const std::vector<glm::vec3>& b, int pelvis) {
    float jump = 0;
    for (std::size_t j = 0; j < a.size(); ++j) jump = std::max(jump, glm::length((b[j] - b[pelvis]) - (a[j] - a[pelvis])));
    return jump;
}

// Row 0 is a T-pose when the step from it to row 1 is ten times the median step of the motion after it.
bool row_0_is_a_t_pose(const std::vector<std::vector<glm::vec3>>& positions, const Clip& clip, const Legs& legs) {
    if (positions.size() < 3) return false;
    std::vector<float> jumps;
    for (std::size_t r = 1; r + 1 < positions.size(); ++r) jumps.push_back(pose_jump(positions[r], positions[r + 1], legs.pelvis));
    std::nth_element(jumps.begin(), jumps.begin() + jumps.size() / 2, jumps.end());
    const float first = pose_jump(positions[0], positions[1], legs.pelvis);
    return first > 10 * jumps[jumps.size() / 2] && first > 0.05f * leg_length(clip, legs.left);
}

// Rows from `first` on that hold the largest value within `window` rows either side (ties to the earliest) and
// stand a quarter of the signal's range above the lowest value there.
std::vector<std::uint32_t> peaks(const std::vector<double>& signal, std::uint32_t first, std::uint32_t window) {
    std::vector<std::uint32_t> found;
    if (signal.size() < first + 3) return found;
    const auto [low_it, high_it] = std::minmax_element(signal.begin() + first, signal.end());
    const double prominence = 0.25 * (*high_it - *low_it);
    const std::uint32_t last = std::uint32_t(signal.size()) - 1;
    for (std::uint32_t r = first + 1; r < last; ++r) {
        bool highest = true;
        double lowest = signal[r];
        for (std::uint32_t q = std::max(first, r > window ? r - window : 0); q <= std::min(last, r + window); ++q) {
            if (signal[q] > signal[r] || (signal[q] == signal[r] && q < r)) highest = false;
            lowest = std::min(lowest, signal[q]);
        }
        if (highest && signal[r] - lowest > prominence) found.push_back(r);
    }
    return found;
}

std::optional<Cycle> first_regular_cycle(const GaitAnalysis& gait, std::uint32_t frames) {
    for (const auto& [foot, rows] : {std::pair{"left", &gait.strikes.left}, std::pair{"right", &gait.strikes.right}})
        for (std::size_t i = 0; i + 1 < rows->size(); ++i) {
            const double start = (*rows)[i], end = (*rows)[i + 1];
            if (gait.regular(end - start) && start - (end - start) / frames >= gait.first_motion_row)
                return Cycle{(*rows)[i], (*rows)[i + 1], foot};
        }
    return std::nullopt;
}

std::string qualified(const Clip& clip, int joint, Channel channel) {
    return clip.joints[joint].name + "." + std::string(channel_name(channel));
}

// About 50 rows spread over the cycle (or the motion): enough to see each channel's swing.
std::vector<std::uint32_t> probe_rows(std::uint32_t first, std::uint32_t last) {
    std::vector<std::uint32_t> rows;
    const std::uint32_t step = std::max(1u, (last - first) / 50);
    for (std::uint32_t row = first; row <= last; row += step) rows.push_back(row);
    return rows;
}

// The position channel, of the pelvis or an ancestor, that moves the pelvis most along `axis` over the motion:
// its range times the pelvis's move along `axis` per unit of it. A constant channel (range 0) is taken only
// where none moves, with a warning.
std::string pelvis_channel(const Clip& clip, GaitAnalysis& gait, const glm::vec3& axis, const std::string& taken,
                           const char* what) {
    Clip probe = clip;   // one channel at a time moved by a unit
    const std::uint32_t width = clip.channel_count();
    const std::vector<std::uint32_t> first = first_columns(clip);
    const std::vector<std::uint32_t> rows = probe_rows(gait.first_motion_row, clip.frame_count - 1);
    std::string best, best_constant;
    double best_score = 0, best_reach = 0.5;   // reach: the pelvis's move along `axis` per unit of the channel
    for (int joint = gait.legs.pelvis; joint >= 0; joint = clip.joints[joint].parent) {
        for (std::size_t c = 0; c < clip.joints[joint].channels.size(); ++c) {
            const Channel channel = clip.joints[joint].channels[c];
            const std::string name = qualified(clip, joint, channel);
            if (channel >= Channel::Xrotation || name == taken) continue;
            const std::uint32_t column = first[joint] + std::uint32_t(c);
            double reach = 0;
            float low = clip.value(gait.first_motion_row, column), high = low;
            for (std::uint32_t row = gait.first_motion_row; row < clip.frame_count; ++row) {
                low = std::min(low, clip.value(row, column));
                high = std::max(high, clip.value(row, column));
            }
            for (std::uint32_t row : rows) {
                float& value = probe.motion[std::size_t(row) * width + column];
                const glm::vec3 before = joint_positions(probe, row)[gait.legs.pelvis];
                value += 1.0f;
                reach += std::abs(glm::dot(joint_positions(probe, row)[gait.legs.pelvis] - before, axis)) / rows.size();
                value -= 1.0f;
            }
            if (reach > 0.5 && reach * (high - low) > best_score) {
                best_score = reach * (high - low);
                best = name;
            } else if (reach > best_reach) {
                best_reach = reach;
                best_constant = name;
            }
        }
    }
    if (!best.empty()) return best;
    if (best_constant.empty())
        throw InputError("no position channel of the pelvis " + clip.joints[gait.legs.pelvis].name +
                         " or its ancestors moves it along " + vector_text(axis) + " for the " + what +
                         " (give --channels)");
    gait.warnings.push_back(best_constant + ", the pelvis " + what + ", is constant over the motion: nothing to "
                            "learn (no position channel moves the pelvis along " + vector_text(axis) + ")");
    return best_constant;
}

// The rotation channel of `joint` that carries the sagittal swing: the one whose motion over `rows` moves the
// `child` joint most along the walking direction (its range times the child's forward move per degree).
struct Flexion {
    Channel channel = Channel::Xrotation;
    float range = 0;   // degrees over the rows, unwrapped
};
Flexion flexion_channel(const Clip& clip, int joint, int child, const glm::vec3& forward,
                        const std::vector<std::uint32_t>& rows) {
    Clip probe = clip;   // one channel at a time turned by a degree
    const std::uint32_t width = clip.channel_count();
    const std::uint32_t first = first_columns(clip)[joint];
    Flexion best;
    double best_score = -1;
    for (std::size_t c = 0; c < clip.joints[joint].channels.size(); ++c) {
        const Channel channel = clip.joints[joint].channels[c];
        if (channel < Channel::Xrotation) continue;
        std::vector<float> values;
        double forward_per_degree = 0;
        for (std::uint32_t row : rows) {
            float& value = probe.motion[std::size_t(row) * width + first + c];
            values.push_back(value);
            const glm::vec3 before = joint_positions(probe, row)[child];
            value += 1.0f;
            forward_per_degree += std::abs(glm::dot(joint_positions(probe, row)[child] - before, forward)) / rows.size();
            value -= 1.0f;
        }
        unwrap_degrees(values);
        const auto [low, high] = std::minmax_element(values.begin(), values.end());
        const float range = *high - *low;
        if (forward_per_degree * range > best_score) {
            best_score = forward_per_degree * range;
            best = {channel, range};
        }
    }
    return best;
}

// Hip and knee flexion, left and right, with a warning for a channel that hardly moves.
void choose_flexion(const Clip& clip, GaitAnalysis& gait) {
    const std::uint32_t first = gait.cycle ? gait.cycle->start_row : gait.first_motion_row;
    const std::uint32_t last = gait.cycle ? gait.cycle->end_row : clip.frame_count - 1;
    const std::vector<std::uint32_t> rows = probe_rows(first, last);
    const Leg& left = gait.legs.left;
    const Leg& right = gait.legs.right;
    const std::pair<int, int> joints[] = {{left.upper, left.lower}, {right.upper, right.lower},
                                          {left.lower, left.foot}, {right.lower, right.foot}};
    const char* names[] = {"left hip", "right hip", "left knee", "right knee"};
    constexpr float kHardlyMoves = 5.0f;   // degrees: a walking hip swings ~40, a knee ~60
    for (int i = 0; i < 4; ++i) {
        const auto [joint, child] = joints[i];
        const std::vector<Channel>& channels = clip.joints[joint].channels;
        if (std::none_of(channels.begin(), channels.end(), [](Channel c) { return c >= Channel::Xrotation; }))
            throw InputError("the " + std::string(names[i]) + " " + clip.joints[joint].name +
                             " has no rotation channel to learn its flexion from (give --channels)");
        const Flexion flexion = flexion_channel(clip, joint, child, gait.forward, rows);
        gait.channels.push_back(qualified(clip, joint, flexion.channel));
        if (flexion.range < kHardlyMoves) {
            std::string range;
            append_number(range, std::round(flexion.range * 10) / 10);
            gait.warnings.push_back(gait.channels.back() + ", the " + names[i] + " flexion, moves only " + range +
                                    " degrees over the cycle: hardly anything to learn (check --channels)");
        }
    }
}

}  // namespace

GaitAnalysis analyse_gait(const Clip& clip, std::uint32_t frames, std::optional<glm::vec3> up) {
    if (clip.frame_count < 2) throw InputError("the clip has " + std::to_string(clip.frame_count) + " rows: no motion to analyse");
    GaitAnalysis gait;
    gait.legs = find_legs(clip);
    Poses positions;
    for (std::uint32_t row = 0; row < clip.frame_count; ++row) positions.push_back(joint_positions(clip, row));
    gait.t_pose_row_0 = row_0_is_a_t_pose(positions, clip, gait.legs);
    gait.first_motion_row = gait.t_pose_row_0 ? 1 : 0;
    if (up) {
        gait.up = *up;
        gait.up_method = "given (--up)";
    } else {
        gait.up = up_from_motion(positions, gait.legs, gait.first_motion_row, gait.up_method);
    }
    gait.forward = forward_from_motion(positions, clip, gait.legs, gait.up, gait.first_motion_row, gait.forward_method);
    gait.lateral = glm::cross(gait.forward, gait.up);
    const auto window = std::uint32_t(std::max(2.0, std::round(0.3 / clip.frame_time)));
    for (const auto& [leg, strikes] : {std::pair{&gait.legs.left, &gait.strikes.left}, std::pair{&gait.legs.right, &gait.strikes.right}}) {
        std::vector<double> ahead;
        for (const std::vector<glm::vec3>& p : positions) ahead.push_back(glm::dot(p[leg->foot] - p[gait.legs.pelvis], gait.forward));
        *strikes = peaks(ahead, gait.first_motion_row, window);
    }
    gait.median_stride = median_stride_rows(gait.strikes);
    gait.cycle = first_regular_cycle(gait, frames);
    const std::string forward_channel = pelvis_channel(clip, gait, gait.forward, "", "forward translation");
    gait.channels = {forward_channel, pelvis_channel(clip, gait, gait.up, forward_channel, "vertical translation")};
    choose_flexion(clip, gait);
    return gait;
}

Legs find_legs(const Clip& clip) {
    Legs legs;
    legs.left = find_leg(clip, Side::left);
    legs.right = find_leg(clip, Side::right);
    if (legs.left.upper >= 0 && legs.right.upper >= 0) {
        legs.pelvis = common_ancestor(clip, legs.left.upper, legs.right.upper);
        return legs;
    }
    std::string joints;
    for (const Joint& joint : clip.joints)
        if (!joint.end_site) joints += " " + joint.name;
    throw InputError(std::string("no ") + (legs.left.upper < 0 ? "left" : "right") +
                     " thigh found (a joint named like LeftUpLeg, UpperLeg_L or L_Thigh with two joints below it); "
                     "the joints:" + joints + " (give --channels and the cycle rows)");
}

double median_stride_rows(const HeelStrikes& strikes) {
    std::vector<double> strides;
    for (const std::vector<std::uint32_t>* rows : {&strikes.left, &strikes.right})
        for (std::size_t i = 0; i + 1 < rows->size(); ++i) strides.push_back(double((*rows)[i + 1]) - (*rows)[i]);
    if (strides.empty()) return 0;
    std::sort(strides.begin(), strides.end());
    const std::size_t half = strides.size() / 2;
    return strides.size() % 2 ? strides[half] : (strides[half - 1] + strides[half]) / 2;
}

void unwrap_degrees(std::vector<float>& values) {
    double shift = 0;
    for (std::size_t i = 1; i < values.size(); ++i) {
        const double previous = values[i - 1];
        const double step = values[i] + shift - previous;
        shift -= 360.0 * std::round(step / 360.0);
        values[i] = float(values[i] + shift);
    }
}

glm::vec3 parse_axis(const std::string& text, const std::string& flag) {
    const std::string lower = lowercase(text);
    const bool negative = starts_with(lower, "-");
    const std::size_t at = negative || starts_with(lower, "+") ? 1 : 0;
    if (lower.size() != at + 1 || lower[at] < 'x' || lower[at] > 'z')
        throw InputError(flag + " " + text + ": expected a file axis, one of +x -x +y -y +z -z");
    return axis_vector(lower[at] - 'x') * (negative ? -1.0f : 1.0f);
}

std::optional<float> constant_value(const Clip& clip, const std::string& channel, std::uint32_t first_row) {
    const std::size_t dot = channel.rfind('.');
    const int column = dot == std::string::npos ? -1 : clip.channel_index(channel.substr(0, dot), channel.substr(dot + 1));
    if (column < 0) throw InputError("the clip has no channel " + channel);
    if (first_row >= clip.frame_count) return std::nullopt;
    for (std::uint32_t row = first_row + 1; row < clip.frame_count; ++row)
        if (clip.value(row, std::uint32_t(column)) != clip.value(first_row, std::uint32_t(column))) return std::nullopt;
    return clip.value(first_row, std::uint32_t(column));
}

}  // namespace pe::motion
