// Forward kinematics of a BVH skeleton: where every joint (End Sites included) is in one frame.
#pragma once
#include <vector>

#include <glm/vec3.hpp>

#include "bvh.hpp"

namespace pe::motion {

// World positions of clip.joints in frame `row`: each joint's local translation is its offset with each position
// channel replacing its axis (a position channel holds the joint's place in its parent's frame, as Blender and
// MotionBuilder read it: a Bandai-Namco rig repeats every OFFSET there, so adding them would double every bone),
// then its rotation channels applied in file order (the BVH convention, angles in degrees).
std::vector<glm::vec3> joint_positions(const Clip& clip, std::uint32_t row);

}  // namespace pe::motion
