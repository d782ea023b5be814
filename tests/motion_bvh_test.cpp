// The BVH reader and writer: the bundled CMU walk (facts from data/SOURCES.md), a tiny hand-written file checked
// value by value, one malformed variant of it per error, and read -> write -> read round trips.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "errors.hpp"
#include "motion/bvh.hpp"

namespace {

using pe::motion::Channel;
using pe::motion::Clip;

const std::string kWalk = std::string(POPENGINE_DATA_DIR) + "/cmu_07_01_walk.bvh";
const std::string kTiny = std::string(POPENGINE_TEST_DATA_DIR) + "/tiny_crlf_tabs.bvh";

std::string file_text(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
}

// The tiny file's lines (CRLF endings), so a test can break one of them.
std::vector<std::string> tiny_lines() {
    const std::string text = file_text(kTiny);
    std::vector<std::string> lines;
    for (std::size_t begin = 0; begin < text.size();) {
        const std::size_t end = text.find("\r\n", begin);
        lines.push_back(text.substr(begin, end - begin));
        begin = end + 2;
    }
    return lines;
}

std::string joined(const std::vector<std::string>& lines) {
    std::string text;
    for (const std::string& line : lines) text += line + "\r\n";
    return text;
}

// The tiny file with line `number` (1-based) replaced.
std::string tiny_with_line(std::size_t number, const std::string& replacement) {
    std::vector<std::string> lines = tiny_lines();
    lines.at(number - 1) = replacement;
    return joined(lines);
}

std::string tiny_first_lines(std::size_t count) {
    std::vector<std::string> lines = tiny_lines();
    lines.resize(count);
    return joined(lines);
}

Clip parse(const std::string& text) {
    std::istringstream in(text);
    return pe::motion::read_bvh(in);
}

void expect_rejected(const std::string& text, const std::string& message_part) {
    try {
        parse(text);
        ADD_FAILURE() << "accepted; expected an InputError with: " << message_part;
    } catch (const pe::InputError& error) {
        const std::string message = error.what();
        EXPECT_NE(message.find("line "), std::string::npos) << message;
        EXPECT_NE(message.find(message_part), std::string::npos) << message;
    }
}

void expect_same_clip(const Clip& a, const Clip& b) {
    ASSERT_EQ(a.joints.size(), b.joints.size());
    for (std::size_t i = 0; i < a.joints.size(); ++i) {
        EXPECT_EQ(a.joints[i].name, b.joints[i].name) << i;
        EXPECT_EQ(a.joints[i].parent, b.joints[i].parent) << i;
        EXPECT_EQ(a.joints[i].end_site, b.joints[i].end_site) << i;
        EXPECT_EQ(a.joints[i].channels, b.joints[i].channels) << i;
        for (int axis = 0; axis < 3; ++axis) EXPECT_EQ(a.joints[i].offset[axis], b.joints[i].offset[axis]) << i;
    }
    EXPECT_EQ(a.frame_time, b.frame_time);
    EXPECT_EQ(a.frame_count, b.frame_count);
    EXPECT_EQ(a.motion, b.motion);
}

TEST(MotionBvh, BundledWalkHasTheSkeletonAndFramesSourcesMdDescribes) {
    EXPECT_EQ(std::filesystem::file_size(kWalk), 241149u) << "data/cmu_07_01_walk.bvh is an unmodified copy";
    const Clip walk = pe::motion::read_bvh_file(kWalk);
    std::vector<std::string> names;
    for (const pe::motion::Joint& joint : walk.joints)
        if (!joint.end_site) names.push_back(joint.name);
    const std::vector<std::string> expected_names{
        "Hips",         "LHipJoint",    "LeftUpLeg",       "LeftLeg",       "LeftFoot",       "LeftToeBase",
        "RHipJoint",    "RightUpLeg",   "RightLeg",        "RightFoot",     "RightToeBase",   "LowerBack",
        "Spine",        "Spine1",       "Neck",            "Neck1",         "Head",           "LeftShoulder",
        "LeftArm",      "LeftForeArm",  "LeftHand",        "LeftFingerBase", "LeftHandIndex1", "LThumb",
        "RightShoulder", "RightArm",    "RightForeArm",    "RightHand",     "RightFingerBase", "RightHandIndex1",
        "RThumb"};
    EXPECT_EQ(names, expected_names);
    EXPECT_EQ(walk.channel_count(), 96u);
    EXPECT_EQ(walk.frame_count, 317u);
    EXPECT_DOUBLE_EQ(walk.frame_time, 0.0083333);
    ASSERT_EQ(walk.motion.size(), 317u * 96u);
    EXPECT_EQ(walk.joints[0].channels, (std::vector<Channel>{Channel::Xposition, Channel::Yposition, Channel::Zposition,
                                                             Channel::Zrotation, Channel::Yrotation, Channel::Xrotation}));
    for (const pe::motion::Joint& joint : walk.joints) {
        if (!joint.end_site && joint.parent >= 0) {
            EXPECT_EQ(joint.channels, (std::vector<Channel>{Channel::Zrotation, Channel::Yrotation, Channel::Xrotation}))
                << joint.name;
        }
    }
    // Row 0, the converter's T-pose, begins "8.8721 15.7511 -31.7081" in the file.
    EXPECT_EQ(walk.value(0, 0), 8.8721f);
    EXPECT_EQ(walk.value(0, 1), 15.7511f);
    EXPECT_EQ(walk.value(0, 2), -31.7081f);
    // SOURCES.md: Hips Y from 15.75 to 17.51, Hips Z from -31.71 to 31.75 over the rows.
    float low_y = 1e9f, high_y = -1e9f, low_z = 1e9f, high_z = -1e9f;
    for (std::uint32_t row = 0; row < walk.frame_count; ++row) {
        low_y = std::min(low_y, walk.value(row, 1));
        high_y = std::max(high_y, walk.value(row, 1));
        low_z = std::min(low_z, walk.value(row, 2));
        high_z = std::max(high_z, walk.value(row, 2));
    }
    EXPECT_NEAR(low_y, 15.75f, 0.005f);
    EXPECT_NEAR(high_y, 17.51f, 0.005f);
    EXPECT_NEAR(low_z, -31.71f, 0.005f);
    EXPECT_NEAR(high_z, 31.75f, 0.005f);
}

TEST(MotionBvh, TinyCrlfTabsFileParsesValueByValue) {
    const Clip tiny = pe::motion::read_bvh_file(kTiny);
    ASSERT_EQ(tiny.joints.size(), 3u);
    const pe::motion::Joint& pelvis = tiny.joints[0];
    const pe::motion::Joint& thigh = tiny.joints[1];
    const pe::motion::Joint& site = tiny.joints[2];
    EXPECT_EQ(pelvis.name, "Pelvis");
    EXPECT_EQ(pelvis.parent, -1);
    EXPECT_FALSE(pelvis.end_site);
    EXPECT_EQ(pelvis.offset, glm::vec3(1.5f, -2.0f, 0.25f));
    EXPECT_EQ(pelvis.channels, (std::vector<Channel>{Channel::Zposition, Channel::Xposition, Channel::Yposition,
                                                     Channel::Yrotation, Channel::Xrotation, Channel::Zrotation}));
    EXPECT_EQ(thigh.name, "Thigh");
    EXPECT_EQ(thigh.parent, 0);
    EXPECT_EQ(thigh.offset, glm::vec3(0.0f, -10.5f, 0.0f));
    EXPECT_EQ(thigh.channels, (std::vector<Channel>{Channel::Xrotation, Channel::Zrotation, Channel::Yrotation}));
    EXPECT_TRUE(site.end_site);
    EXPECT_EQ(site.parent, 1);
    EXPECT_TRUE(site.channels.empty());
    EXPECT_EQ(site.offset, glm::vec3(0.0f, -8.0f, 0.1f));

    EXPECT_EQ(tiny.channel_count(), 9u);
    EXPECT_EQ(tiny.frame_count, 2u);
    EXPECT_DOUBLE_EQ(tiny.frame_time, 0.04);
    EXPECT_EQ(tiny.motion, (std::vector<float>{1, 2, 3, 4, 5, 6, 7, 8, 9, -1.5f, 2.25f, 0.5f, 10, 20, 30, -40, 50, -60}));
    EXPECT_EQ(tiny.channel_index("Pelvis", "Zposition"), 0);
    EXPECT_EQ(tiny.channel_index("Pelvis", "Zrotation"), 5);
    EXPECT_EQ(tiny.channel_index("Thigh", "Zrotation"), 7);
    EXPECT_EQ(tiny.channel_index("Thigh", "Xposition"), -1);
    EXPECT_EQ(tiny.channel_index("Knee", "Xrotation"), -1);
    EXPECT_EQ(tiny.value(1, 7), 50.0f);
}

TEST(MotionBvh, LfAndSpacesParseLikeCrlfAndTabs) {
    std::string text = file_text(kTiny);
    std::string plain;
    for (char c : text)
        if (c != '\r') plain += c == '\t' ? ' ' : c;
    expect_same_clip(parse(plain), parse(text));
}

TEST(MotionBvh, TruncatedHierarchyNamesTheLineAndTheOpenJoint) {
    expect_rejected(tiny_first_lines(9), "line 10: expected JOINT, End Site or '}' in Thigh, got end of input");
    expect_rejected(tiny_first_lines(3), "line 4: expected 'OFFSET' in ROOT Pelvis");
}

TEST(MotionBvh, MissingBraceNamesTheJoint) {
    expect_rejected(tiny_with_line(7, "\tOFFSET 0 0 0"), "line 7: expected '{' after JOINT Thigh, got 'OFFSET'");
}

TEST(MotionBvh, MissingMotionIsAnError) {
    expect_rejected(tiny_first_lines(15), "line 16: expected 'MOTION' after the hierarchy, got end of input");
    expect_rejected(tiny_with_line(16, "MOTON"), "line 16: expected 'MOTION'");
}

TEST(MotionBvh, FramesCountMustMatchTheRows) {
    expect_rejected(tiny_with_line(17, "Frames: 3"), "line 21: expected MOTION row 2 of Frames: 3");
    expect_rejected(tiny_with_line(17, "Frames: 1"), "line 20: more MOTION rows than Frames: 1");
    expect_rejected(tiny_first_lines(19), "line 20: expected MOTION row 1 of Frames: 2");
}

TEST(MotionBvh, NonNumericValueNamesRowAndValue) {
    expect_rejected(tiny_with_line(19, "1 2 x 4 5 6 7 8 9"), "line 19: expected a number for value 2 of MOTION row 0, got 'x'");
    expect_rejected(tiny_with_line(19, "1 2 3 4 nan 6 7 8 9"), "line 19: expected a number for value 4");
    expect_rejected(tiny_with_line(19, "1 2 3 4 5 6 7 8 0x9"), "line 19: expected a number for value 8");
    expect_rejected(tiny_with_line(4, "\tOFFSET 1.5 -2 abc"), "line 4: expected a number in the OFFSET of ROOT Pelvis");
}

TEST(MotionBvh, RowWithTooFewOrTooManyValues) {
    expect_rejected(tiny_with_line(20, "1 2 3 4 5 6 7 8"), "line 20: MOTION row 1 has 8 values, expected 9");
    expect_rejected(tiny_with_line(20, "1 2 3 4 5 6 7 8 9 10"), "line 20: MOTION row 1 has more than 9 values");
}

TEST(MotionBvh, AbsurdFramesCountIsRejectedBeforeAnyAllocation) {
    expect_rejected(tiny_with_line(17, "Frames: 4000000000"), "line 17: Frames: 4000000000 x 9 channels is more than");
    expect_rejected(tiny_with_line(17, "Frames: 99999999999999999999999"), "line 17: expected a frame count");
    expect_rejected(tiny_with_line(17, "Frames: -2"), "line 17: expected a frame count");
}

TEST(MotionBvh, BadChannelsAndFrameTime) {
    expect_rejected(tiny_with_line(9, "CHANNELS 7 Xrotation"), "line 9: expected a channel count from 1 to 6");
    expect_rejected(tiny_with_line(9, "CHANNELS 0"), "line 9: expected a channel count from 1 to 6");
    expect_rejected(tiny_with_line(9, "CHANNELS 3 Xrotation Zrotation Wrotation"), "line 9: expected a channel name");
    expect_rejected(tiny_with_line(9, "CHANNELS 3 Xrotation Zrotation Xrotation"), "line 9: JOINT Thigh lists 'Xrotation' twice");
    expect_rejected(tiny_with_line(6, "JOINT Pelvis"), "line 6: a second joint named 'Pelvis'");
    expect_rejected(tiny_with_line(18, "Frame Time: 0"), "line 18: expected a positive number of seconds");
    expect_rejected(tiny_with_line(18, "Frame Time: 0.04 0.05"), "line 18: expected the end of the line after Frame Time");
    expect_rejected(tiny_with_line(12, "OFFSET 0 0 0 CHANNELS 3"), "line 12: expected '}' closing the End Site of Thigh");
}

TEST(MotionBvh, JointCountIsBoundedAndDeepNestingNeedsNoRecursion) {
    const auto nested = [](std::size_t joints) {
        std::string text = "HIERARCHY\nROOT J0\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n";
        for (std::size_t j = 1; j < joints; ++j)
            text += "JOINT J" + std::to_string(j) + "\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n";
        for (std::size_t j = 0; j < joints; ++j) text += "}\n";
        text += "MOTION\nFrames: 1\nFrame Time: 1\n";
        for (std::size_t j = 0; j < joints; ++j) text += "1 ";
        return text + "\n";
    };
    EXPECT_EQ(parse(nested(pe::motion::kMaxBvhJoints)).joints.size(), pe::motion::kMaxBvhJoints);
    // Joint 4096 (0-based) starts on line 2 + 4096 * 4.
    expect_rejected(nested(pe::motion::kMaxBvhJoints + 1), "line 16386: more than 4096 joints");
}

TEST(MotionBvh, UnreadableFileNamesThePath) {
    const std::string missing = std::string(POPENGINE_TEST_DATA_DIR) + "/no_such_file.bvh";
    try {
        pe::motion::read_bvh_file(missing);
        ADD_FAILURE() << "opened a missing file";
    } catch (const pe::InputError& error) {
        EXPECT_NE(std::string(error.what()).find(missing), std::string::npos) << error.what();
    }
}

TEST(MotionBvh, RoundTripReadWriteReadIsExact) {
    for (const std::string& path : {kWalk, kTiny}) {
        const Clip original = pe::motion::read_bvh_file(path);
        std::ostringstream written;
        pe::motion::write_bvh(written, original);
        expect_same_clip(parse(written.str()), original);
    }
}

TEST(MotionBvh, RoundTripKeepsAwkwardFloatsExact) {
    Clip clip = pe::motion::read_bvh_file(kTiny);
    clip.motion = {0.1f, 1.0f / 3.0f, -1e-30f, 3.4e38f, 1.17549435e-38f, 16777217.0f, -0.0f, 1e-45f, 123456.789f,
                   2.0f / 3.0f, 1e7f, -7e-7f, 0.0083333f, 1.5f, -2.25f, 1e30f, 5e-39f, 100.0f};
    clip.frame_time = 1.0 / 120.0;
    std::ostringstream written;
    pe::motion::write_bvh(written, clip);
    expect_same_clip(parse(written.str()), clip);
}

TEST(MotionBvh, FileWriteReplacesAtomicallyAndRejectsAnUnwritableFolder) {
    const std::filesystem::path folder = std::filesystem::temp_directory_path() / "popengine_motion_bvh_test";
    std::filesystem::remove_all(folder);
    std::filesystem::create_directories(folder);
    const std::string target = (folder / "tiny.bvh").string();
    const Clip tiny = pe::motion::read_bvh_file(kTiny);
    pe::motion::write_bvh_file(target, tiny);
    pe::motion::write_bvh_file(target, tiny);   // over an existing file
    expect_same_clip(pe::motion::read_bvh_file(target), tiny);
    EXPECT_EQ(std::distance(std::filesystem::directory_iterator(folder), std::filesystem::directory_iterator()), 1)
        << "no temporary file is left behind";

    Clip broken = tiny;
    broken.motion.pop_back();
    EXPECT_THROW(pe::motion::write_bvh_file(target, broken), pe::InputError);
    expect_same_clip(pe::motion::read_bvh_file(target), tiny);   // the earlier result is intact

    const std::string unwritable = (folder / "no_such_folder" / "walk.bvh").string();
    try {
        pe::motion::write_bvh_file(unwritable, tiny);
        ADD_FAILURE() << "wrote into a missing folder";
    } catch (const pe::InputError& error) {
        EXPECT_NE(std::string(error.what()).find(unwritable), std::string::npos) << error.what();
    }
    std::filesystem::remove_all(folder);
}

TEST(MotionBvh, WriterRejectsClipsItCouldNotReadBack) {
    const Clip tiny = pe::motion::read_bvh_file(kTiny);
    std::ostringstream out;
    Clip spaced = tiny;
    spaced.joints[1].name = "Left Thigh";
    EXPECT_THROW(pe::motion::write_bvh(out, spaced), pe::InputError);
    Clip not_finite = tiny;
    not_finite.motion[3] = std::numeric_limits<float>::infinity();
    EXPECT_THROW(pe::motion::write_bvh(out, not_finite), pe::InputError);
    Clip orphan = tiny;
    orphan.joints[1].parent = 2;
    EXPECT_THROW(pe::motion::write_bvh(out, orphan), pe::InputError);
    EXPECT_TRUE(out.str().empty()) << "nothing is written before the clip is checked";
}

}  // namespace
