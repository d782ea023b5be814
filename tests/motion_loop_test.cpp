// Loop closure (motion/loop.hpp) on hand-made cycles whose corrected values are worked out by hand.
#include <gtest/gtest.h>

#include "errors.hpp"
#include "motion/loop.hpp"

namespace {

using pe::motion::Reference;

// A forward translation that advances 1 a frame and a rotation that swings out and back, over 5 frames.
Reference cycle() {
    return Reference{{"Hips.Zposition", "LeftUpLeg.Xrotation"}, {-1.0f, -10.0f}, 5,
                     {0, 0, 1, 10, 2, 20, 3, 10, 4, 0}};
}

TEST(LoopClosure, CarriesTheForwardTravelAndLoopsTheRotationBack) {
    const pe::motion::LoopTarget target = pe::motion::loop_target(cycle(), {5.0f, -5.0f});
    EXPECT_EQ(target.carried, (std::vector<bool>{true, false}));   // net 5 over a path of 5; net -5 over 45
    EXPECT_EQ(target.displacement, (std::vector<float>{5.0f, 0.0f}));
    EXPECT_EQ(target.recorded_step, (std::vector<float>{1.0f, -5.0f}));   // sample F - frame F-1
    EXPECT_EQ(target.normal_step, (std::vector<float>{1.0f, 10.0f}));
}

TEST(LoopClosure, SpreadsTheResidualSoTheSeamStepsAsRecorded) {
    const pe::motion::LoopTarget target = pe::motion::loop_target(cycle(), {5.0f, -5.0f});
    const Reference learned{cycle().channels, cycle().start, 5, {0, 0, 1.5f, 12, 2.5f, 18, 3, 14, 3.2f, 8}};
    // Forward: seam 0 + 5 - 3.2 = 1.8 against 1, residual 0.8, frame f + 0.8 (f / 4 - 1/2) = + 0.2 f - 0.4.
    // Rotation: seam 0 - 8 = -8 against -5, residual -3, frame f - 0.75 f + 1.5. The shifts sum to 0 over the
    // frames: the first and last frames move by half the residual each, the middle one not at all.
    EXPECT_NEAR(pe::motion::closing_steps(learned, target)[0], 1.8f, 1e-6f);
    const Reference closed = pe::motion::close_loop(learned, target);
    const std::vector<float> expected = {-0.4f, 1.5f, 1.3f, 12.75f, 2.5f, 18, 3.2f, 13.25f, 3.6f, 6.5f};
    for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_NEAR(closed.values[i], expected[i], 1e-5f) << i;
    EXPECT_EQ(closed.start, learned.start);
    const std::vector<float> seam = pe::motion::closing_steps(closed, target);
    EXPECT_NEAR(seam[0], 1.0f, 1e-5f);
    EXPECT_NEAR(seam[1], -5.0f, 1e-5f);
}

// Without sample F (a CSV reference) the cycle's last step is continued: 4 + 1 and 0 - 10.
TEST(LoopClosure, WithoutTheEndPoseContinuesTheLastStep) {
    const pe::motion::LoopTarget target = pe::motion::loop_target(cycle(), {});
    EXPECT_EQ(target.end_pose, (std::vector<float>{5.0f, -10.0f}));
    EXPECT_EQ(target.recorded_step, (std::vector<float>{1.0f, -10.0f}));
}

TEST(LoopClosure, AnEndPoseOfOtherChannelsIsAnInputError) {
    EXPECT_THROW(pe::motion::loop_target(cycle(), {1.0f}), pe::InputError);
}

}  // namespace
