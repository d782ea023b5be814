// What a walk's BVH says about its gait: which joints are the pelvis and the legs (CMU, Mixamo and
// UpperLeg_L-style names), which way is up and forward, whether row 0 is a T-pose, each foot's heel strikes, one
// full gait cycle, and the six learnable channels (pelvis forward and vertical translation, hip and knee flexion
// of both legs) with the flexion axis chosen from the motion.
#pragma once
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "bvh.hpp"

namespace pe::motion {

// Indices into Clip::joints.
struct Leg {
    int upper = -1;   // the thigh: LeftUpLeg, mixamorig:LeftUpLeg, UpperLeg_L, L_Thigh ...
    int lower = -1;   // the shin: the next joint down the thigh's chain
    int foot = -1;    // the next joint (or End Site) below the shin
};

struct Legs {
    int pelvis = 0;   // the joint the legs hang from: the thighs' closest common ancestor
    Leg left, right;
};

// The thighs are found by name (a side token: Left, L_, _L, .L ...; a part: UpLeg, UpperLeg, Thigh, Hip), the
// shin and foot by following the thigh's chain, so any shin or foot name works; the pelvis is the thighs' closest
// common ancestor. No thigh on a side is an InputError listing the joints.
Legs find_legs(const Clip& clip);

// Heel strikes: the rows where a foot is farthest ahead of the pelvis along the walking direction (Zeni et al.
// 2008), local maxima over 0.3 s either side with a clear drop around them.
struct HeelStrikes {
    std::vector<std::uint32_t> left, right;
};

struct Cycle {
    std::uint32_t start_row = 0;   // a heel strike
    std::uint32_t end_row = 0;     // the same foot's next heel strike
    std::string foot;              // "left" or "right"
};

// A cycle is regular when its length is within this fraction of the clip's median stride; only a regular one is
// learned from (a heel strike missed or doubled makes a cycle twice or half as long).
inline constexpr double kRegularStrideTolerance = 0.25;

struct GaitAnalysis {
    Legs legs;
    // Found by forward kinematics of the motion, never from the rest pose's OFFSETs (which on some rigs point
    // along the bones): up is the file axis along which the pelvis sits above the feet, forward the pelvis's
    // horizontal travel (or, for a walk in place, its facing); the sagittal plane holds both.
    glm::vec3 up{0, 1, 0};        // unit file axis
    glm::vec3 forward{0, 0, 1};   // unit, horizontal
    glm::vec3 lateral{-1, 0, 0};  // forward x up: the sagittal plane's normal, to the walker's right
    std::string up_method, forward_method;   // how each was found, for inspect
    double median_stride = 0;     // rows, median_stride_rows(strikes)
    bool t_pose_row_0 = false;    // row 0 is a pose far from the motion that follows (the CMU converter's T-pose)
    std::uint32_t first_motion_row = 0;   // 1 when row 0 is a T-pose
    HeelStrikes strikes;
    // The first regular cycle (left foot first) whose start pose lies in the motion; none where no cycle is regular.
    std::optional<Cycle> cycle;
    // The six, "Joint.Channel", in ReferenceSpec's order. The pelvis's are the position channels (its own or an
    // ancestor's) that move it along forward and up in this motion.
    std::vector<std::string> channels;
    std::vector<std::string> warnings;   // e.g. a flexion channel that hardly moves, a pelvis channel that never does

    bool regular(double cycle_rows) const {
        return median_stride > 0 && std::abs(cycle_rows / median_stride - 1) <= kRegularStrideTolerance;
    }
};

// `frames` is the number of samples the cycle will be resampled to: the start pose, one sample step before the
// cycle, must lie on motion rows. `up`, where given (a unit file axis), replaces the one found from the motion.
// Throws InputError where the legs or the pelvis channels are not found.
GaitAnalysis analyse_gait(const Clip& clip, std::uint32_t frames = 25, std::optional<glm::vec3> up = std::nullopt);

// "+y", "-z", "x" (= "+x") ... as a unit file axis; anything else is an InputError naming `flag`.
glm::vec3 parse_axis(const std::string& text, const std::string& flag);

// The value of a "Joint.Channel" column where it is the same on every row from `first_row` on (nothing to
// learn), else nothing. A channel the clip lacks is an InputError.
std::optional<float> constant_value(const Clip& clip, const std::string& channel, std::uint32_t first_row);

// The same-foot stride in rows: the median interval between a foot's heel strikes; 0 with fewer than two.
double median_stride_rows(const HeelStrikes& strikes);

// Angles are continuous: a step between consecutive values beyond 180 degrees is taken the short way round.
void unwrap_degrees(std::vector<float>& values);

}  // namespace pe::motion
