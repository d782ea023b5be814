// Every real walk the repository ships (data/, tests/data/; sources and terms in their SOURCES.md), as a user
// meets it: inspected and learned with no flags. The heel strikes are checked against a second, independent
// forward kinematics written here (double precision, its own rotation matrices) and the joints and axes each
// file's SOURCES.md names; the written clips' foot skating and ground penetration are measured by the same.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "motion/bvh.hpp"
#include "motion_skeletons.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using pe::motion::Channel;
using pe::motion::Clip;
using Vec = std::array<double, 3>;
using Mat = std::array<Vec, 3>;   // rows

Mat multiply(const Mat& a, const Mat& b) {
    Mat c{};
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            for (int k = 0; k < 3; ++k) c[i][j] += a[i][k] * b[k][j];
    return c;
}

Vec times(const Mat& a, const Vec& v) {
    Vec r{};
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) r[i] += a[i][k] * v[k];
    return r;
}

// A right-handed rotation by `degrees` about file axis `axis` (0 X, 1 Y, 2 Z).
Mat rotation(int axis, double degrees) {
    const double c = std::cos(degrees * M_PI / 180), s = std::sin(degrees * M_PI / 180);
    const int i = (axis + 1) % 3, j = (axis + 2) % 3;
    Mat m{};
    m[axis][axis] = 1;
    m[i][i] = c;
    m[i][j] = -s;
    m[j][i] = s;
    m[j][j] = c;
    return m;
}

// World positions of every joint in `row`: position = parent's + parent's rotation x the local place (the offset,
// each position channel replacing its axis), rotation = parent's x the channels' rotations in file order.
std::vector<Vec> positions(const Clip& clip, std::uint32_t row) {
    std::vector<Vec> at(clip.joints.size());
    std::vector<Mat> turn(clip.joints.size());
    std::size_t column = std::size_t(row) * clip.channel_count();
    for (std::size_t j = 0; j < clip.joints.size(); ++j) {
        const pe::motion::Joint& joint = clip.joints[j];
        Vec local = {joint.offset.x, joint.offset.y, joint.offset.z};
        Mat spin = rotation(0, 0);
        for (Channel channel : joint.channels) {
            const double value = clip.motion[column++];
            const int axis = int(channel) % 3;
            if (channel < Channel::Xrotation)
                local[axis] = value;
            else
                spin = multiply(spin, rotation(axis, value));
        }
        if (joint.parent < 0) {
            at[j] = local;
            turn[j] = spin;
        } else {
            const Vec moved = times(turn[joint.parent], local);
            for (int a = 0; a < 3; ++a) at[j][a] = at[joint.parent][a] + moved[a];
            turn[j] = multiply(turn[joint.parent], spin);
        }
    }
    return at;
}

int joint_index(const Clip& clip, const std::string& name) {
    for (std::size_t j = 0; j < clip.joints.size(); ++j)
        if (clip.joints[j].name == name) return int(j);
    ADD_FAILURE() << "no joint " << name;
    return 0;
}

// What each file's SOURCES.md says: the pelvis and ankle joints, the up axis (Y for all), row 0 a T-pose or not.
struct Walk {
    fs::path file;
    std::string pelvis, left_foot, right_foot;
    std::uint32_t first_row;
};

std::vector<Walk> corpus() {
    const fs::path data = POPENGINE_DATA_DIR, tests = POPENGINE_TEST_DATA_DIR;
    return {{data / "cmu_07_01_walk.bvh", "Hips", "LeftFoot", "RightFoot", 1},
            {tests / "cmu_08_01_walk.bvh", "Hips", "LeftFoot", "RightFoot", 1},
            {tests / "bandai2_walk_active_001.bvh", "Hips", "Foot_L", "Foot_R", 0}};
}

constexpr int kUp = 1;

// Heel strikes by Zeni et al.: the rows where the ankle is farthest ahead of the pelvis along the pelvis's travel,
// each the largest within 0.3 s either side and ahead of the pelvis by more than the mean.
std::vector<int> heel_strikes(const Clip& clip, const Walk& walk, const std::string& foot) {
    const int pelvis = joint_index(clip, walk.pelvis), ankle = joint_index(clip, foot);
    const Vec first = positions(clip, walk.first_row)[pelvis], last = positions(clip, clip.frame_count - 1)[pelvis];
    Vec travel = {last[0] - first[0], 0, last[2] - first[2]};
    const double length = std::hypot(travel[0], travel[2]);
    std::vector<double> ahead;
    for (std::uint32_t row = walk.first_row; row < clip.frame_count; ++row) {
        const std::vector<Vec> p = positions(clip, row);
        ahead.push_back(((p[ankle][0] - p[pelvis][0]) * travel[0] + (p[ankle][2] - p[pelvis][2]) * travel[2]) / length);
    }
    double mean = 0;
    for (double a : ahead) mean += a / double(ahead.size());
    const int window = int(std::lround(0.3 / clip.frame_time));
    std::vector<int> rows;
    for (int r = 1; r + 1 < int(ahead.size()); ++r) {
        bool largest = ahead[r] > mean;
        for (int q = std::max(0, r - window); q <= std::min(int(ahead.size()) - 1, r + window); ++q)
            if (ahead[q] > ahead[r] || (ahead[q] == ahead[r] && q < r)) largest = false;
        if (largest) rows.push_back(r + int(walk.first_row));
    }
    return rows;
}

void expect_within_3_rows(const std::vector<std::uint32_t>& found, const std::vector<int>& expected, const std::string& what) {
    ASSERT_EQ(found.size(), expected.size()) << what << ": " << testing::PrintToString(found) << " against "
                                             << testing::PrintToString(expected);
    for (std::size_t i = 0; i < found.size(); ++i) EXPECT_NEAR(int(found[i]), expected[i], 3) << what << " strike " << i;
}

TEST(MotionCorpus, InspectFindsTheHeelStrikesTheIndependentKinematicsFind) {
    for (const Walk& walk : corpus()) {
        const pe::test::CommandResult run = pe::test::run_cli("inspect " + walk.file.string() + " --json");
        ASSERT_EQ(run.exit_code, 0) << run.output;
        const nlohmann::json inspected = nlohmann::json::parse(run.output);
        const Clip clip = pe::motion::read_bvh_file(walk.file.string());
        EXPECT_EQ(inspected.at("up"), nlohmann::json({0, 1, 0})) << walk.file;
        EXPECT_EQ(inspected.at("pelvis"), walk.pelvis) << walk.file;
        EXPECT_GT(std::abs(inspected.at("forward").at(2).get<double>()), 0.99) << walk.file << ": every walk goes along Z";
        const nlohmann::json& strikes = inspected.at("heel_strikes");
        expect_within_3_rows(strikes.at("left").get<std::vector<std::uint32_t>>(), heel_strikes(clip, walk, walk.left_foot),
                             walk.file.string() + " left");
        expect_within_3_rows(strikes.at("right").get<std::vector<std::uint32_t>>(), heel_strikes(clip, walk, walk.right_foot),
                             walk.file.string() + " right");
        EXPECT_FALSE(inspected.at("cycle").is_null()) << walk.file;
    }
}

// The numbers for the Bandai walk, found by hand with the foot-ahead-of-hips rule.
TEST(MotionCorpus, TheBandaiWalkIsReadByItsMotionNotItsRestPose) {
    const fs::path file = fs::path(POPENGINE_TEST_DATA_DIR) / "bandai2_walk_active_001.bvh";
    const nlohmann::json inspected = nlohmann::json::parse(pe::test::run_cli("inspect " + file.string() + " --json").output);
    expect_within_3_rows(inspected.at("heel_strikes").at("left").get<std::vector<std::uint32_t>>(),
                         {14, 44, 74, 104, 134, 164, 194}, "left");
    expect_within_3_rows(inspected.at("heel_strikes").at("right").get<std::vector<std::uint32_t>>(),
                         {29, 58, 89, 119, 149, 180}, "right");
    EXPECT_EQ(inspected.at("mapping").at("pelvis forward"), "Hips.Zposition");
    EXPECT_EQ(inspected.at("mapping").at("pelvis vertical"), "Hips.Yposition");
}

// Per foot: the horizontal travel of the ankle between consecutive rows where the reference's ankle is in stance
// (within 1% of the pelvis's height above it of its lowest), summed; and the lowest ankle height.
struct Feet {
    double slide = 0, lowest = 1e30;
};

std::array<Feet, 2> measure_feet(const Clip& clip, const Clip& reference, const Walk& walk) {
    const int pelvis = joint_index(reference, walk.pelvis);
    const int ankles[2] = {joint_index(reference, walk.left_foot), joint_index(reference, walk.right_foot)};
    std::array<Feet, 2> feet;
    for (int side = 0; side < 2; ++side) {
        std::vector<double> height;
        double floor = 1e30, pelvis_height = 0;
        for (std::uint32_t row = 0; row < reference.frame_count; ++row) {
            const std::vector<Vec> p = positions(reference, row);
            height.push_back(p[ankles[side]][kUp]);
            floor = std::min(floor, height.back());
            pelvis_height += p[pelvis][kUp] / reference.frame_count;
        }
        const double stance = floor + 0.01 * (pelvis_height - floor);
        for (std::uint32_t row = 0; row < clip.frame_count; ++row) {
            const Vec here = positions(clip, row)[ankles[side]];
            feet[side].lowest = std::min(feet[side].lowest, here[kUp]);
            if (row + 1 == clip.frame_count || height[row] > stance || height[row + 1] > stance) continue;
            const Vec next = positions(clip, row + 1)[ankles[side]];
            feet[side].slide += std::hypot(next[0] - here[0], next[2] - here[2]);
        }
    }
    return feet;
}

bool holds_null(const nlohmann::json& json) {
    if (json.is_null()) return true;
    if (json.is_structured())
        for (const nlohmann::json& item : json)
            if (holds_null(item)) return true;
    return false;
}

// Learned with no flags but fewer runs (CI has two cores): the GA's clip keeps its stance feet within twice the
// reference's slide and sinks no deeper than the reference's lowest point (less 1% of the pelvis height), and
// the pictures stand upright.
TEST(MotionCorpus, LearnWithNoFlagsWritesClipsThatDoNotSkate) {
    for (const Walk& walk : corpus()) {
        pe::test::TemporaryFolder folder("corpus_learn");
        const fs::path out = folder.path() / "results";
        const pe::test::CommandResult run =
            pe::test::run_cli("learn --backend cpu --runs 4 --bvh " + walk.file.string() + " --out " + out.string());
        ASSERT_EQ(run.exit_code, 0) << run.output;
        for (const char* bad : {"inf", "nan", "NaN"}) EXPECT_EQ(run.output.find(bad), std::string::npos) << bad << run.output;
        const nlohmann::json summary = nlohmann::json::parse(std::ifstream(out / "summary.json"));
        EXPECT_FALSE(holds_null(summary)) << walk.file;
        EXPECT_EQ(summary.at("channels").at(0), walk.pelvis + ".Zposition") << walk.file;
        EXPECT_EQ(summary.at("channels").at(1), walk.pelvis + ".Yposition") << walk.file;
        for (const char* picture : {"filmstrip.svg", "preview.svg"})
            EXPECT_GT(pe::test::first_skeleton_aspect(out / picture), 1.2) << walk.file << " " << picture << ": not upright";
        const Clip source = pe::motion::read_bvh_file(walk.file.string());
        const Clip reference = pe::motion::read_bvh_file((out / "reference_cycle.bvh").string());
        const Clip learned = pe::motion::read_bvh_file((out / "ga_learned.bvh").string());
        EXPECT_NEAR(learned.frame_time, source.frame_time, 1e-3 * source.frame_time) << "the source's frame rate";
        ASSERT_EQ(learned.frame_count, reference.frame_count);
        const std::array<Feet, 2> ours = measure_feet(learned, reference, walk), theirs = measure_feet(reference, reference, walk);
        const double pelvis_height = positions(reference, 0)[joint_index(reference, walk.pelvis)][kUp];
        for (int side = 0; side < 2; ++side) {
            std::cout << walk.file.filename().string() << (side ? " right" : " left") << " ankle: stance slide "
                      << ours[side].slide << " (reference " << theirs[side].slide << "), lowest " << ours[side].lowest
                      << " (reference " << theirs[side].lowest << ")\n";
            EXPECT_LE(ours[side].slide, 2 * theirs[side].slide) << walk.file << " side " << side;
            EXPECT_GE(ours[side].lowest, theirs[side].lowest - 0.01 * pelvis_height) << walk.file << " side " << side;
        }
    }
}

}  // namespace
