#include "loop.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "../errors.hpp"

namespace pe::motion {
namespace {

// The reference's last step continued: where sample F would be if the cycle went on as it ended.
std::vector<float> continued_end(const Reference& reference) {
    std::vector<float> end;
    const std::uint32_t last = reference.frames - 1;
    for (std::uint32_t t = 0; t < reference.transforms(); ++t) end.push_back(reference.value(last, t) + reference.increment(last, t));
    return end;
}

}  // namespace

LoopTarget loop_target(const Reference& reference, std::vector<float> end_pose) {
    if (reference.frames == 0) throw InputError("loop closure: the reference has no frames");
    if (end_pose.empty()) end_pose = continued_end(reference);
    if (end_pose.size() != reference.transforms())
        throw InputError("loop closure: " + std::to_string(end_pose.size()) + " end values for " +
                         std::to_string(reference.transforms()) + " channels");
    LoopTarget target;
    const std::uint32_t last = reference.frames - 1;
    for (std::uint32_t t = 0; t < reference.transforms(); ++t) {
        // The path from frame 0 to sample F, and the largest increment over the cycle.
        float path = std::abs(end_pose[t] - reference.value(last, t));
        for (std::uint32_t f = 1; f < reference.frames; ++f) path += std::abs(reference.increment(f, t));
        const float normal = reference.largest_increment(t);
        const float net = end_pose[t] - reference.value(0, t);
        const bool carried = std::abs(net) > 0.5f * path;
        target.carried.push_back(carried);
        target.displacement.push_back(carried ? net : 0.0f);
        target.recorded_step.push_back(end_pose[t] - reference.value(last, t));
        target.normal_step.push_back(normal);
    }
    target.end_pose = std::move(end_pose);
    return target;
}

std::vector<float> closing_steps(const Reference& motion, const LoopTarget& target) {
    std::vector<float> steps;
    for (std::uint32_t t = 0; t < motion.transforms(); ++t)
        steps.push_back(motion.value(0, t) + target.displacement[t] - motion.value(motion.frames - 1, t));
    return steps;
}

Reference close_loop(const Reference& learned, const LoopTarget& target) {
    if (learned.transforms() != target.end_pose.size())
        throw InputError("loop closure: the learned motion has " + std::to_string(learned.transforms()) +
                         " channels, the target " + std::to_string(target.end_pose.size()));
    Reference closed = learned;
    if (learned.frames < 2) return closed;   // one frame: its closing step is the displacement, which no shift changes
    const std::vector<float> steps = closing_steps(learned, target);
    const double spans = double(learned.frames - 1);
    for (std::uint32_t t = 0; t < learned.transforms(); ++t) {
        const double residual = double(steps[t]) - target.recorded_step[t];
        for (std::uint32_t f = 0; f < learned.frames; ++f)
            closed.values[std::size_t(f) * learned.transforms() + t] =
                float(learned.value(f, t) + residual * (double(f) / spans - 0.5));
    }
    return closed;
}

}  // namespace pe::motion
