// The CMU walk shipped with popengine (data/cmu_07_01_walk.bvh, compiled into the library; terms and the
// acknowledgement in data/SOURCES.md): the main job's default reference.
#pragma once
#include <string_view>

#include "bvh.hpp"

namespace pe::motion {

std::string_view bundled_walk_bvh();
// The bundled walk, parsed.
Clip bundled_walk();
inline constexpr const char* kBundledWalkName = "cmu_07_01_walk.bvh";

}  // namespace pe::motion
