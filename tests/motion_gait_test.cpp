// The gait found from a walk's kinematics: on the bundled CMU walk against the heel strikes marked in
// data/SOURCES.md, and on the same motion re-expressed in other conventions (tests/motion_skeletons.hpp), where
// everything found must be the same motion's.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "errors.hpp"
#include "motion/gait.hpp"
#include "motion/kinematics.hpp"
#include "motion/reference.hpp"
#include "motion_skeletons.hpp"

namespace {

using pe::motion::analyse_gait;
using pe::motion::GaitAnalysis;
using pe::test::bundled_walk_file;

const std::vector<std::string> kCmuChannels = {"Hips.Zposition",       "Hips.Yposition",   "LeftUpLeg.Xrotation",
                                               "RightUpLeg.Xrotation", "LeftLeg.Xrotation", "RightLeg.Xrotation"};

void expect_near_rows(const std::vector<std::uint32_t>& found, const std::vector<int>& marked) {
    ASSERT_EQ(found.size(), marked.size());
    for (std::size_t i = 0; i < marked.size(); ++i) EXPECT_NEAR(int(found[i]), marked[i], 3) << "strike " << i;
}

TEST(MotionGait, UnwrapTakesEachStepTheShortWayRound) {
    std::vector<float> values = {170, -170, -150, 175, -178, 177};
    pe::motion::unwrap_degrees(values);
    EXPECT_EQ(values, (std::vector<float>{170, 190, 210, 175, 182, 177}));
}

// data/SOURCES.md: left heel strikes at 55, 186 and 312, right at 121 and 250 (+-2-3 rows), row 0 a T-pose.
TEST(MotionGait, BundledWalkStrikesTPoseAndChannelsAreTheMarkedOnes) {
    const GaitAnalysis gait = analyse_gait(bundled_walk_file());
    EXPECT_TRUE(gait.t_pose_row_0);
    expect_near_rows(gait.strikes.left, {55, 186, 312});
    expect_near_rows(gait.strikes.right, {121, 250});
    ASSERT_TRUE(gait.cycle);
    EXPECT_EQ(gait.cycle->foot, "left");
    EXPECT_EQ(gait.cycle->start_row, gait.strikes.left[0]);
    EXPECT_EQ(gait.cycle->end_row, gait.strikes.left[1]);
    EXPECT_EQ(gait.channels, kCmuChannels);
    EXPECT_EQ(gait.up, glm::vec3(0, 1, 0));
    EXPECT_GT(gait.forward.z, 0.95f);   // the subject walks toward +Z
    EXPECT_TRUE(gait.warnings.empty());
}

TEST(MotionGait, WithoutTheTPoseRowNothingIsDroppedAndEveryStrikeIsOneRowEarlier) {
    const GaitAnalysis walk = analyse_gait(bundled_walk_file());
    const GaitAnalysis cut = analyse_gait(pe::test::without_row_0(bundled_walk_file()));
    EXPECT_FALSE(cut.t_pose_row_0);
    EXPECT_EQ(cut.first_motion_row, 0u);
    ASSERT_EQ(cut.strikes.left.size(), walk.strikes.left.size());
    for (std::size_t i = 0; i < walk.strikes.left.size(); ++i) EXPECT_EQ(cut.strikes.left[i] + 1, walk.strikes.left[i]);
}

TEST(MotionGait, MixamoAndUpperLegNamesMapToTheSameJoints) {
    const GaitAnalysis walk = analyse_gait(bundled_walk_file());
    const GaitAnalysis mixamo = analyse_gait(pe::test::renamed(bundled_walk_file(), pe::test::mixamo_name));
    std::vector<std::string> expected;
    for (const std::string& channel : kCmuChannels) expected.push_back("mixamorig:" + channel);
    EXPECT_EQ(mixamo.channels, expected);
    EXPECT_EQ(mixamo.strikes.left, walk.strikes.left);
    const GaitAnalysis upper = analyse_gait(pe::test::renamed(bundled_walk_file(), pe::test::upper_leg_name));
    EXPECT_EQ(upper.channels, (std::vector<std::string>{"Hips.Zposition", "Hips.Yposition", "UpperLeg_L.Xrotation",
                                                        "UpperLeg_R.Xrotation", "LowerLeg_L.Xrotation", "LowerLeg_R.Xrotation"}));
    EXPECT_EQ(upper.strikes.right, walk.strikes.right);
}

// Z up, six channels a joint: flexion is now the Y rotation, the walk goes along X and the height is Z.
TEST(MotionGait, AZUpSixChannelSkeletonFlexesAboutY) {
    const GaitAnalysis walk = analyse_gait(bundled_walk_file());
    const pe::motion::Clip clip =
        pe::test::z_up(pe::test::six_channels_per_joint(pe::test::renamed(bundled_walk_file(), pe::test::upper_leg_name)));
    const GaitAnalysis gait = analyse_gait(clip);
    EXPECT_EQ(gait.up, glm::vec3(0, 0, 1));
    EXPECT_GT(gait.forward.x, 0.95f);
    EXPECT_EQ(gait.channels, (std::vector<std::string>{"Hips.Xposition", "Hips.Zposition", "UpperLeg_L.Yrotation",
                                                       "UpperLeg_R.Yrotation", "LowerLeg_L.Yrotation", "LowerLeg_R.Yrotation"}));
    EXPECT_EQ(gait.t_pose_row_0, walk.t_pose_row_0);
    EXPECT_EQ(gait.strikes.left, walk.strikes.left);
    EXPECT_EQ(gait.strikes.right, walk.strikes.right);
}

// The left hip and knee rewritten so their angles cross +-180 each stride: the same poses, so the same strikes
// and channels; the reference, unwrapped, is the original's plus a constant 180 (mod 360), so its increments
// are the original's and the largest one stays a normal frame step.
TEST(MotionGait, AnglesAcross180AreUnwrappedBeforeResampling) {
    const pe::motion::Clip shifted = pe::test::across_180(pe::test::across_180(bundled_walk_file(), "LeftUpLeg"), "LeftLeg");
    const int column = shifted.channel_index("LeftUpLeg", "Xrotation");
    float low = 180, high = -180;
    for (std::uint32_t row = 1; row < shifted.frame_count; ++row) {
        low = std::min(low, shifted.value(row, column));
        high = std::max(high, shifted.value(row, column));
    }
    ASSERT_GT(high - low, 300.0f) << "the construction crosses +-180";
    const auto toe = [](const pe::motion::Clip& clip, std::uint32_t row) { return pe::motion::joint_positions(clip, row)[5]; };
    EXPECT_LT(glm::length(toe(shifted, 100) - toe(bundled_walk_file(), 100)), 1e-3f) << "the same pose (LeftToeBase)";

    const GaitAnalysis walk = analyse_gait(bundled_walk_file());
    const GaitAnalysis gait = analyse_gait(shifted);
    EXPECT_EQ(gait.strikes.left, walk.strikes.left);
    EXPECT_EQ(gait.channels, walk.channels);
    pe::motion::ReferenceSpec spec;
    spec.channels = walk.channels;
    const pe::motion::Reference original = pe::motion::extract_reference(bundled_walk_file(), spec);
    const pe::motion::Reference unwrapped = pe::motion::extract_reference(shifted, spec);
    for (std::uint32_t t : {2u, 4u}) {   // LeftUpLeg and LeftLeg
        const float offset = unwrapped.value(0, t) - original.value(0, t);
        EXPECT_NEAR(std::remainder(offset, 360.0f), 180.0f * (offset > 0 ? 1 : -1), 1e-3f);
        for (std::uint32_t f = 0; f < spec.frames; ++f)
            EXPECT_NEAR(unwrapped.increment(f, t), original.increment(f, t), 1e-3f) << "frame " << f << " channel " << t;
    }
    EXPECT_NEAR(unwrapped.largest_increment(), original.largest_increment(), 1e-3f);
}

TEST(MotionGait, AKneeThatHardlyMovesIsWarnedAbout) {
    pe::motion::Clip clip = bundled_walk_file();
    for (const char* channel : {"Zrotation", "Yrotation", "Xrotation"}) {
        const int column = clip.channel_index("LeftLeg", channel);
        for (std::uint32_t row = 0; row < clip.frame_count; ++row)
            clip.motion[std::size_t(row) * clip.channel_count() + column] = 10.0f + 0.1f * (row % 3);
    }
    const GaitAnalysis gait = analyse_gait(clip);
    ASSERT_EQ(gait.warnings.size(), 1u);
    EXPECT_NE(gait.warnings[0].find("left knee"), std::string::npos) << gait.warnings[0];
    EXPECT_NE(gait.warnings[0].find("LeftLeg."), std::string::npos) << gait.warnings[0];
}

TEST(MotionGait, ASkeletonWithoutLegsIsAnErrorListingItsJoints) {
    const pe::motion::Clip clip = pe::test::renamed(bundled_walk_file(), [](const std::string& name) {
        if (name == "LHipJoint") return std::string("AHipJoint");
        return name.rfind("Left", 0) == 0 ? std::string("A").append(name, 4) : name;
    });
    try {
        analyse_gait(clip);
        ADD_FAILURE() << "no InputError";
    } catch (const pe::InputError& error) {
        EXPECT_NE(std::string(error.what()).find("no left thigh"), std::string::npos) << error.what();
        EXPECT_NE(std::string(error.what()).find("AUpLeg"), std::string::npos) << error.what();
    }
}

// Rotations in X Y Z order: the same poses (checked on every joint of a row), so the same strikes and joints;
// flexion is still the X rotation.
TEST(MotionGait, AnotherAxisOrderGivesTheSameGait) {
    const pe::motion::Clip xyz = pe::test::xyz_order(bundled_walk_file());
    const std::vector<glm::vec3> expected = pe::motion::joint_positions(bundled_walk_file(), 150);
    const std::vector<glm::vec3> found = pe::motion::joint_positions(xyz, 150);
    for (std::size_t j = 0; j < expected.size(); ++j) EXPECT_LT(glm::length(found[j] - expected[j]), 1e-3f) << "joint " << j;
    const GaitAnalysis walk = analyse_gait(bundled_walk_file());
    const GaitAnalysis gait = analyse_gait(xyz);
    EXPECT_EQ(gait.strikes.left, walk.strikes.left);
    EXPECT_EQ(gait.strikes.right, walk.strikes.right);
    EXPECT_EQ(gait.channels, walk.channels);
}

}  // namespace

namespace {

pe::motion::Clip first_rows(pe::motion::Clip clip, std::uint32_t rows) {
    clip.frame_count = rows;
    clip.motion.resize(std::size_t(rows) * clip.channel_count());
    return clip;
}

}  // namespace

// A pelvis channel that never moves is learned only where none moves, and then with a warning naming it.
TEST(MotionGait, AConstantPelvisHeightIsWarnedAbout) {
    pe::motion::Clip clip = bundled_walk_file();
    const int column = clip.channel_index("Hips", "Yposition");
    for (std::uint32_t row = 0; row < clip.frame_count; ++row) clip.motion[std::size_t(row) * clip.channel_count() + column] = 16.0f;
    const GaitAnalysis gait = analyse_gait(clip);
    EXPECT_EQ(gait.channels[1], "Hips.Yposition");
    ASSERT_EQ(gait.warnings.size(), 1u);
    EXPECT_NE(gait.warnings[0].find("Hips.Yposition, the pelvis vertical translation, is constant"), std::string::npos)
        << gait.warnings[0];
    EXPECT_EQ(pe::motion::constant_value(clip, "Hips.Yposition", 1), 16.0f);
    EXPECT_FALSE(pe::motion::constant_value(clip, "Hips.Zposition", 1));
}

// --up replaces the axis found; the text names a signed file axis.
TEST(MotionGait, AGivenUpAxisIsUsed) {
    EXPECT_EQ(pe::motion::parse_axis("+z", "--up"), glm::vec3(0, 0, 1));
    EXPECT_EQ(pe::motion::parse_axis("-Y", "--up"), glm::vec3(0, -1, 0));
    EXPECT_EQ(pe::motion::parse_axis("x", "--up"), glm::vec3(1, 0, 0));
    for (const char* bad : {"", "w", "+", "zz", "-+x"}) EXPECT_THROW(pe::motion::parse_axis(bad, "--up"), pe::InputError) << bad;
    const GaitAnalysis found = analyse_gait(bundled_walk_file());
    EXPECT_NE(found.up_method.find("from the motion"), std::string::npos) << found.up_method;
    const GaitAnalysis given = analyse_gait(bundled_walk_file(), 25, glm::vec3(0, 1, 0));
    EXPECT_EQ(given.up_method, "given (--up)");
    EXPECT_EQ(given.strikes.left, found.strikes.left);
}

// Regular: within 25% of the median stride. The bundled walk's strides are 131, 126 and 129 rows (median 129).
TEST(MotionGait, OnlyACycleNearTheMedianStrideIsRegular) {
    const GaitAnalysis gait = analyse_gait(bundled_walk_file());
    EXPECT_EQ(gait.median_stride, 129);
    EXPECT_TRUE(gait.regular(129 * 0.75 + 0.01));
    EXPECT_TRUE(gait.regular(129 * 1.25 - 0.01));
    EXPECT_FALSE(gait.regular(129 * 0.75 - 0.01));
    EXPECT_FALSE(gait.regular(129 * 1.25 + 0.01));
    // Rows 0 to 150 hold one heel strike of each foot: no cycle, and no stride to judge one by.
    const GaitAnalysis cut = analyse_gait(first_rows(bundled_walk_file(), 151));
    EXPECT_FALSE(cut.cycle);
    EXPECT_FALSE(cut.regular(129));
}
