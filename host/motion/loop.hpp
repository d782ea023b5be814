// Making a learned gait cycle loop: its last frame must step to its first the way the recorded walk steps from
// the cycle's last sample into the next cycle, so a looped playback does not pop.
//
// How: a final correction on the host, the same for both controllers. The controllers learn frames 0..F-1 from the
// start pose and nothing in their costs ties frame F-1 to frame 0, so a learned clip's closing step can be several
// normal steps (the bundled walk: 10-21 degrees). Each channel's residual (its closing step minus the recorded one)
// is spread linearly over the clip, frame f moved by residual x (f / (F-1) - 1/2): every frame step changes by
// residual / (F-1), the closing step becomes the recorded one exactly, and the shifts average zero over the
// frames, so no frame moves by more than half the residual and the clip's mean pose stays the learned one (the
// start pose, which no playback shows, keeps its value). Why centred, not with frame 0 kept: the residual is
// mostly the recorded walk's own (the bundled cycle's pelvis is 0.57 units, 0.62 of its range, higher at the next
// heel strike than at this one) and the endpoints' learning error, not a drift from frame 0, so keeping frame 0
// put all of it on the last frames: that alone made the pelvis height of a clip that followed the reference
// exactly off by 0.31 of its range on average (centred: 0.16).
// Why not a closure term in the GA's cost or QL's reward: the clustered GA costs each frame alone and QL's reward
// is per frame, so such a term would change both kernels and (for QL) make the frame no longer a Markov state, and
// it would still only pull the end towards the start, not close it. A cyclic reference (frame F = frame 0) changes
// what is learned but not how close the learned end comes.
//
// A channel whose net change over the cycle exceeds half the path it travels (the sum of its |steps|: the walk's
// forward travel, which mostly goes one way) is carried: its clip loops back by the recorded displacement, as any
// root-motion cycle does, so its closing step is measured after adding that displacement. Every other channel (rotations, the vertical bob) loops back to its own start.
#pragma once
#include <cstdint>
#include <vector>

#include "reference.hpp"

namespace pe::motion {

struct LoopTarget {
    std::vector<float> end_pose;         // per channel: the reference at sample F (the next cycle's first sample)
    std::vector<bool> carried;           // per channel: its net change over the cycle is carried, not looped back
    std::vector<float> displacement;     // per channel: end_pose - frame 0 where carried, else 0
    std::vector<float> recorded_step;    // per channel: end_pose - frame F-1, the step the loop should make
    std::vector<float> normal_step;      // per channel: the reference's largest |increment| over the cycle
};

// `end_pose`: the reference at sample F (motion/reference.hpp: cycle_end_pose). A reference read from CSV has no
// sample F: pass {} and its last step is continued (2 x frame F-1 - frame F-2, or from the start pose at F = 1).
// Throws InputError where end_pose does not match the reference's channels.
LoopTarget loop_target(const Reference& reference, std::vector<float> end_pose);

// Per channel: frame 0 + displacement - frame F-1, the step a looped playback of `motion` makes at its seam.
std::vector<float> closing_steps(const Reference& motion, const LoopTarget& target);

// `learned` with each channel's closing step made the recorded one (the linear correction above).
Reference close_loop(const Reference& learned, const LoopTarget& target);

}  // namespace pe::motion
