// The learning reference cut from the bundled walk: channel choice, resampling over the gait cycle, its errors,
// the CSV format and the learned clip written back onto the skeleton.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <sstream>

#include "errors.hpp"
#include "motion/bvh.hpp"
#include "motion/reference.hpp"

namespace {

using pe::motion::Clip;
using pe::motion::Reference;
using pe::motion::ReferenceSpec;

const std::string kWalk = std::string(POPENGINE_DATA_DIR) + "/cmu_07_01_walk.bvh";

const Clip& walk() {
    static const Clip clip = pe::motion::read_bvh_file(kWalk);
    return clip;
}

// Columns of the default channels in the walk's rows, counted by hand from the joint order in data/SOURCES.md:
// Hips has 6 channels (X Y Z position, then Z Y X rotation), every later joint 3 (Z Y X rotation).
// Hips.Zposition 2, Hips.Yposition 1; LeftUpLeg (joint 2) 9..11, RightUpLeg (joint 7) 24..26,
// LeftLeg (joint 3) 12..14, RightLeg (joint 8) 27..29, Xrotation being the last of each.
const std::vector<std::uint32_t> kDefaultColumns{2, 1, 11, 26, 14, 29};

float lerp_rows(std::uint32_t column, std::uint32_t below, double fraction) {
    const double a = walk().value(below, column);
    const double b = walk().value(below + 1, column);
    return static_cast<float>(a + (b - a) * fraction);
}

void expect_error_mentions(const std::function<void()>& action, const std::vector<std::string>& parts) {
    try {
        action();
        ADD_FAILURE() << "no InputError";
    } catch (const pe::InputError& error) {
        const std::string message = error.what();
        for (const std::string& part : parts) EXPECT_NE(message.find(part), std::string::npos) << message;
    }
}

TEST(MotionReference, DefaultColumnsAreTheHandCountedOnes) {
    const ReferenceSpec spec;
    for (std::size_t t = 0; t < spec.channels.size(); ++t) {
        const std::string& name = spec.channels[t];
        const std::size_t dot = name.rfind('.');
        EXPECT_EQ(walk().channel_index(name.substr(0, dot), name.substr(dot + 1)), int(kDefaultColumns[t])) << name;
    }
}

TEST(MotionReference, DefaultSpecGivesSixChannelsByTwentyFiveFramesStartingAtRow55) {
    const Reference reference = pe::motion::extract_reference(walk());
    EXPECT_EQ(reference.transforms(), 6u);
    EXPECT_EQ(reference.frames, 25u);
    ASSERT_EQ(reference.values.size(), 150u);
    ASSERT_EQ(reference.start.size(), 6u);
    EXPECT_EQ(reference.channels, ReferenceSpec().channels);
    // Sample 0 is row 55 itself, with no interpolation; the file's row 55 begins 8.8187 16.2277 -20.9795.
    for (std::uint32_t t = 0; t < 6; ++t) EXPECT_EQ(reference.value(0, t), walk().value(55, kDefaultColumns[t])) << t;
    EXPECT_EQ(reference.value(0, 0), -20.9795f);
    EXPECT_EQ(reference.value(0, 1), 16.2277f);
}

TEST(MotionReference, SamplesBetweenRowsAreInterpolated) {
    const Reference reference = pe::motion::extract_reference(walk());
    // Sample 1 sits at row 55 + 131/25 = 60.24: 0.24 of the way from row 60 to row 61. In the file Hips.Zposition
    // is -19.8674 at row 60 and -19.6389 at row 61.
    EXPECT_NEAR(reference.value(1, 0), -19.8674 + 0.24 * (-19.6389 - -19.8674), 1e-4);
    for (std::uint32_t t = 0; t < 6; ++t)
        EXPECT_NEAR(reference.value(1, t), lerp_rows(kDefaultColumns[t], 60, 0.24), 1e-4) << t;
    // Sample 24, the last, at 55 + 24 * 5.24 = 180.76; the start pose, sample -1, at 55 - 5.24 = 49.76.
    for (std::uint32_t t = 0; t < 6; ++t) {
        EXPECT_NEAR(reference.value(24, t), lerp_rows(kDefaultColumns[t], 180, 0.76), 1e-4) << t;
        EXPECT_NEAR(reference.start[t], lerp_rows(kDefaultColumns[t], 49, 0.76), 1e-4) << t;
    }
    // Not the nearest row: the interpolated value differs from both neighbours where they differ.
    EXPECT_NE(reference.value(1, 0), walk().value(60, 2));
    EXPECT_NE(reference.value(1, 0), walk().value(61, 2));
}

TEST(MotionReference, IncrementsFollowFromTheStartPose) {
    const Reference reference = pe::motion::extract_reference(walk());
    float largest = 0.0f;
    for (std::uint32_t t = 0; t < 6; ++t) {
        largest = std::max(largest, std::abs(reference.value(0, t) - reference.start[t]));
        for (std::uint32_t f = 1; f < 25; ++f)
            largest = std::max(largest, std::abs(reference.value(f, t) - reference.value(f - 1, t)));
    }
    EXPECT_EQ(reference.largest_increment(), largest);
    EXPECT_GT(largest, 1.0f);   // a walk moves: the waist advances about 5 units per sample
}

TEST(MotionReference, MissingJointOrChannelIsNamedWithWhatExists) {
    ReferenceSpec spec;
    spec.channels = {"Hips.Zposition", "Tail.Xrotation"};
    expect_error_mentions([&] { pe::motion::extract_reference(walk(), spec); }, {"Tail", "LeftUpLeg", "RThumb"});
    spec.channels = {"LeftLeg.Xposition"};
    expect_error_mentions([&] { pe::motion::extract_reference(walk(), spec); },
                          {"LeftLeg", "Xposition", "Zrotation Yrotation Xrotation"});
    spec.channels = {"Hips"};
    expect_error_mentions([&] { pe::motion::extract_reference(walk(), spec); }, {"Hips", "Joint.Channel"});
}

TEST(MotionReference, CycleOutsideTheClipIsNamedWithTheClipsRows) {
    ReferenceSpec spec;
    spec.cycle_end_row = 400;
    expect_error_mentions([&] { pe::motion::extract_reference(walk(), spec); }, {"55 to 400", "317 rows"});
    spec.cycle_end_row = 316;   // the last row: allowed
    EXPECT_NO_THROW(pe::motion::extract_reference(walk(), spec));
    spec.cycle_start_row = 0;   // the T-pose row is dropped
    expect_error_mentions([&] { pe::motion::extract_reference(walk(), spec); }, {"0 to 316", "row 0 dropped"});
    spec.cycle_end_row = 50;
    spec.cycle_start_row = 60;
    expect_error_mentions([&] { pe::motion::extract_reference(walk(), spec); }, {"60 to 50", "increasing"});
}

TEST(MotionReference, DroppingRowZeroKeepsRowNumbersButForbidsSamplingIt) {
    ReferenceSpec spec;
    spec.cycle_start_row = 2;
    spec.cycle_end_row = 27;   // one row per sample: the start pose is row 1
    const Reference from_row_1 = pe::motion::extract_reference(walk(), spec);
    for (std::uint32_t t = 0; t < 6; ++t) {
        EXPECT_EQ(from_row_1.start[t], walk().value(1, kDefaultColumns[t]));
        EXPECT_EQ(from_row_1.value(0, t), walk().value(2, kDefaultColumns[t]));
    }
    spec.cycle_start_row = 1;
    spec.cycle_end_row = 26;   // the start pose would be the T-pose row 0
    expect_error_mentions([&] { pe::motion::extract_reference(walk(), spec); }, {"start pose", "row 0"});
    spec.drop_first_row = false;
    const Reference with_row_0 = pe::motion::extract_reference(walk(), spec);
    for (std::uint32_t t = 0; t < 6; ++t) EXPECT_EQ(with_row_0.start[t], walk().value(0, kDefaultColumns[t]));
}

TEST(MotionReference, CsvRoundTripIsExact) {
    const Reference reference = pe::motion::extract_reference(walk());
    std::ostringstream written;
    pe::motion::write_reference_csv(written, reference);
    const std::string text = written.str();
    EXPECT_EQ(text.substr(0, text.find('\n')),
              "Hips.Zposition,Hips.Yposition,LeftUpLeg.Xrotation,RightUpLeg.Xrotation,LeftLeg.Xrotation,RightLeg.Xrotation");
    EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1 + 1 + 25);
    std::istringstream in(text);
    const Reference read = pe::motion::read_reference_csv(in);
    EXPECT_EQ(read.channels, reference.channels);
    EXPECT_EQ(read.frames, reference.frames);
    EXPECT_EQ(read.start, reference.start);
    EXPECT_EQ(read.values, reference.values);

    const std::filesystem::path folder = std::filesystem::temp_directory_path() / "popengine_motion_reference_test";
    std::filesystem::remove_all(folder);
    std::filesystem::create_directories(folder);
    const std::string path = (folder / "reference.csv").string();
    pe::motion::write_reference_csv_file(path, reference);
    EXPECT_EQ(pe::motion::read_reference_csv_file(path).values, reference.values);
    const std::string unwritable = (folder / "missing" / "reference.csv").string();
    expect_error_mentions([&] { pe::motion::write_reference_csv_file(unwritable, reference); }, {unwritable});
    std::filesystem::remove_all(folder);
}

TEST(MotionReference, CsvErrorsNameTheLine) {
    const auto read = [](const std::string& text) {
        std::istringstream in(text);
        return pe::motion::read_reference_csv(in);
    };
    const Reference crlf = read("a.Xrotation, b.Yposition\r\n1,2\r\n\r\n3, 4\r\n");
    EXPECT_EQ(crlf.channels, (std::vector<std::string>{"a.Xrotation", "b.Yposition"}));
    EXPECT_EQ(crlf.start, (std::vector<float>{1, 2}));
    EXPECT_EQ(crlf.values, (std::vector<float>{3, 4}));
    EXPECT_EQ(crlf.frames, 1u);
    expect_error_mentions([&] { read("a,b\n1,2\n3\n"); }, {"line 3:", "expected 2 values"});
    expect_error_mentions([&] { read("a,b\n1,2\n3,x\n"); }, {"line 3:", "expected a number, got 'x'"});
    expect_error_mentions([&] { read("a,,b\n"); }, {"line 1:", "empty name"});
    expect_error_mentions([&] { read("a,b\n1,2\n"); }, {"line 3:", "at least one frame row"});
    expect_error_mentions([&] { read(""); }, {"line 1:", "header"});
}

TEST(MotionReference, ApplyLearnedReplacesTheLearnedChannelsAndResamplesTheRest) {
    const ReferenceSpec spec;
    Reference learned = pe::motion::extract_reference(walk(), spec);
    for (std::size_t i = 0; i < learned.values.size(); ++i) learned.values[i] = 1000.0f + float(i);
    const Clip clip = pe::motion::apply_learned(walk(), spec, learned);
    EXPECT_EQ(clip.frame_count, 25u);
    EXPECT_DOUBLE_EQ(clip.frame_time, 0.0083333 * 131 / 25);
    EXPECT_EQ(clip.joints.size(), walk().joints.size());
    ASSERT_EQ(clip.motion.size(), 25u * 96u);
    for (std::uint32_t k = 0; k < 25; ++k) {
        for (std::uint32_t t = 0; t < 6; ++t)
            EXPECT_EQ(clip.value(k, kDefaultColumns[t]), 1000.0f + float(k * 6 + t)) << k << " " << t;
    }
    // Hips.Xposition (column 0) and LeftFoot.Xrotation (column 17) are not learned: resampled from the walk.
    for (std::uint32_t column : {0u, 17u}) {
        EXPECT_EQ(clip.value(0, column), walk().value(55, column));
        EXPECT_NEAR(clip.value(1, column), lerp_rows(column, 60, 0.24), 1e-4);
        EXPECT_NEAR(clip.value(24, column), lerp_rows(column, 180, 0.76), 1e-4);
    }
    // The learned clip is a valid BVH file that reads back the same.
    std::ostringstream written;
    pe::motion::write_bvh(written, clip);
    std::istringstream in(written.str());
    EXPECT_EQ(pe::motion::read_bvh(in).motion, clip.motion);
}

TEST(MotionReference, ApplyLearnedRejectsMismatchedFrames) {
    ReferenceSpec spec;
    Reference learned = pe::motion::extract_reference(walk(), spec);
    spec.frames = 24;
    expect_error_mentions([&] { pe::motion::apply_learned(walk(), spec, learned); }, {"25 frames", "24 frames"});
    learned.channels[0] = "Hips.Wposition";
    spec.frames = 25;
    expect_error_mentions([&] { pe::motion::apply_learned(walk(), spec, learned); }, {"Wposition"});
}

// 0.0083333 x 131 / 24 = 0.045485929166...: written to the nanosecond, as a BVH file would state it.
TEST(MotionReference, ResampledFrameTimeIsRoundedToTheNanosecond) {
    ReferenceSpec spec;
    spec.frames = 24;
    EXPECT_EQ(spec.frame_time(walk()), 0.045485929);
    std::ostringstream out;
    pe::motion::write_bvh(out, pe::motion::apply_learned(walk(), spec, pe::motion::extract_reference(walk(), spec)));
    EXPECT_NE(out.str().find("\nFrame Time: 0.045485929\n"), std::string::npos);
}

}  // namespace
