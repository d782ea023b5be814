// The learning reference: F frames of T learnable transformation values (the paper: 25 frames of waist z and y
// translation and the x-rotation of both hips and knees), and the pose the character starts from.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace pe::motion {

struct Reference {
    std::vector<std::string> channels;   // T names, e.g. "Hips.Zposition", "LeftUpLeg.Xrotation"
    std::vector<float> start;            // T values: the pose one frame step before frame 0
    std::uint32_t frames = 0;            // F
    std::vector<float> values;           // F x T, frame-major: values[f * T + t]

    std::uint32_t transforms() const { return static_cast<std::uint32_t>(channels.size()); }
    float value(std::uint32_t frame, std::uint32_t transform) const { return values[std::size_t(frame) * transforms() + transform]; }
    // values[f] - values[f-1], with values[-1] = start.
    float increment(std::uint32_t frame, std::uint32_t transform) const {
        return value(frame, transform) - (frame == 0 ? start[transform] : value(frame - 1, transform));
    }
    // The largest |increment| over every frame and transform: the GA's gene range [-m, m].
    float largest_increment() const;
};

}  // namespace pe::motion
