// `popengine inspect` as a user runs it: on the bundled walk (its heel strikes are marked in data/SOURCES.md)
// and on a generated UpperLeg_L-style, Z-up skeleton of the same motion.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "motion_skeletons.hpp"
#include "test_support.hpp"

namespace {

const std::string kWalk = std::string(POPENGINE_DATA_DIR) + "/cmu_07_01_walk.bvh";

TEST(Inspect, TextShowsTheTreeTPoseStrikesCycleAndChannels) {
    const pe::test::CommandResult run = pe::test::run_cli("inspect " + kWalk);
    ASSERT_EQ(run.exit_code, 0) << run.output;
    for (const char* part : {"317 rows", "frame time 0.0083333 s", "row 0: a T-pose", "\n      LeftUpLeg  [Zrotation Yrotation Xrotation]",
                             "left heel strikes at rows:", "cycle popengine would use: rows",
                             "left hip flexion: LeftUpLeg.Xrotation", "pelvis forward: Hips.Zposition"})
        EXPECT_NE(run.output.find(part), std::string::npos) << part << "\n" << run.output;
}

TEST(Inspect, JsonHoldsTheSameFindings) {
    const pe::test::CommandResult run = pe::test::run_cli("inspect " + kWalk + " --json");
    ASSERT_EQ(run.exit_code, 0) << run.output;
    const nlohmann::json json = nlohmann::json::parse(run.output);
    EXPECT_EQ(json.at("frames"), 317);
    EXPECT_EQ(json.at("channels"), 96);
    EXPECT_EQ(json.at("joints").size(), 31u);   // data/SOURCES.md: 31 joints, End Sites not counted
    EXPECT_EQ(json.at("joints").at(0).at("channels").size(), 6u);
    EXPECT_TRUE(json.at("t_pose_row_0").get<bool>());
    EXPECT_EQ(json.at("heel_strikes").at("left").size(), 3u);
    EXPECT_EQ(json.at("heel_strikes").at("right").size(), 2u);
    EXPECT_EQ(json.at("cycles").at("left").size(), 2u);
    EXPECT_EQ(json.at("cycle").at("start_row"), json.at("heel_strikes").at("left").at(0));
    EXPECT_EQ(json.at("mapping").at("right knee flexion"), "RightLeg.Xrotation");
}

TEST(Inspect, AGeneratedZUpSkeletonMapsItsYRotations) {
    pe::test::TemporaryFolder folder("inspect_zup");
    const std::string path = (folder.path() / "zup.bvh").string();
    pe::motion::write_bvh_file(path, pe::test::z_up(pe::test::six_channels_per_joint(
                                         pe::test::renamed(pe::test::bundled_walk_file(), pe::test::upper_leg_name))));
    const pe::test::CommandResult run = pe::test::run_cli("inspect " + path + " --json");
    ASSERT_EQ(run.exit_code, 0) << run.output;
    const nlohmann::json json = nlohmann::json::parse(run.output);
    EXPECT_EQ(json.at("mapping").at("left hip flexion"), "UpperLeg_L.Yrotation");
    EXPECT_EQ(json.at("mapping").at("pelvis vertical"), "Hips.Zposition");
}

TEST(Inspect, AMissingOrBrokenFileExitsTwoNamingIt) {
    const pe::test::CommandResult missing = pe::test::run_cli("inspect /nonexistent/walk.bvh");
    EXPECT_EQ(missing.exit_code, 2) << missing.output;
    EXPECT_NE(missing.output.find("/nonexistent/walk.bvh"), std::string::npos) << missing.output;
    const pe::test::CommandResult bad_flag = pe::test::run_cli("inspect " + kWalk + " --jsn");
    EXPECT_EQ(bad_flag.exit_code, 2) << bad_flag.output;
}

}  // namespace
