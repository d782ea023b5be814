// What a walk's BVH says about its gait: which joints are the pelvis and the legs (CMU, Mixamo and
// UpperLeg_L-style names), which way is up and forward, whether row 0 is a T-pose, each foot's heel strikes, one
// full gait cycle, and the six learnable channels (pelvis forward and vertical translation, hip and knee flexion
// of both legs) with the flexion axis chosen from the motion.
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "motion/bvh.hpp"

namespace pe::motion {

// Indices into Clip::joints.
struct Leg {
    int upper = -1;   // the thigh: LeftUpLeg, mixamorig:LeftUpLeg, UpperLeg_L, L_Thigh ...
    int lower = -1;   // the shin: the next joint down the thigh's chain
    int foot = -1;    // the next joint (or End Site) below the shin
};

struct Legs {
    int pelvis = 0;   // the ROOT
    Leg left, right;
};

// The thighs are found by name (a side token: Left, L_, _L, .L ...; a part: UpLeg, UpperLeg, Thigh, Hip), the
// shin and foot by following the thigh's chain, so any shin or foot name works. No thigh on a side is an
// InputError listing the joints.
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

struct GaitAnalysis {
    Legs legs;
    glm::vec3 up{0, 1, 0};        // unit axis of the file's frame: the legs point down along -up
    glm::vec3 forward{0, 0, 1};   // unit, horizontal: the pelvis's travel over the clip (or its facing)
    bool t_pose_row_0 = false;    // row 0 is a pose far from the motion that follows (the CMU converter's T-pose)
    std::uint32_t first_motion_row = 0;   // 1 when row 0 is a T-pose
    HeelStrikes strikes;
    std::optional<Cycle> cycle;   // the first full cycle (left foot first) whose start pose lies in the motion
    std::vector<std::string> channels;   // the six, "Joint.Channel", in ReferenceSpec's order
    std::vector<std::string> warnings;   // e.g. a flexion channel that hardly moves
};

// `frames` is the number of samples the cycle will be resampled to: the start pose, one sample step before the
// cycle, must lie on motion rows. Throws InputError where the legs or the pelvis channels are not found.
GaitAnalysis analyse_gait(const Clip& clip, std::uint32_t frames = 25);

// The same-foot stride in rows: the median interval between a foot's heel strikes; 0 with fewer than two.
double median_stride_rows(const HeelStrikes& strikes);

// Angles are continuous: a step between consecutive values beyond 180 degrees is taken the short way round.
void unwrap_degrees(std::vector<float>& values);

}  // namespace pe::motion
