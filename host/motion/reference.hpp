// The learning reference: F frames of T learnable transformation values (the paper: 25 frames of waist z and y
// translation and the x-rotation of both hips and knees), and the pose the character starts from.
#pragma once
#include <cmath>
#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "bvh.hpp"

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
    // The largest |increment| over every frame and transform, or over the frames of one transform.
    float largest_increment() const;
    float largest_increment(std::uint32_t transform) const;
};

// Which channels to learn and which stretch of a clip is one gait cycle. The defaults are the bundled CMU walk's
// left-heel-strike cycle (data/SOURCES.md), the ones analyse_gait (motion/gait.hpp) finds on it; the CLI fills a
// spec from analyse_gait unless the user gives the channels and rows. Rows are 0-based MOTION rows that count the CMU T-pose as row 0,
// as SOURCES.md counts them; dropping that row keeps every other row's number.
struct ReferenceSpec {
    // "Joint.Channel": the waist's forward and vertical translation, then hip and knee flexion, left and right.
    std::vector<std::string> channels = {"Hips.Zposition",       "Hips.Yposition",   "LeftUpLeg.Xrotation",
                                         "RightUpLeg.Xrotation", "LeftLeg.Xrotation", "RightLeg.Xrotation"};
    double cycle_start_row = 55;   // left heel strike
    double cycle_end_row = 186;    // the next left heel strike
    std::uint32_t frames = 25;     // F
    // Row 0 is not motion (the CMU converter's T-pose): no sample, the start pose included, may touch it.
    bool drop_first_row = true;

    // The looping convention: sample k sits at row start + k * (end - start) / F for k = 0..F-1, so sample F
    // would be the cycle end and the cycle repeats seamlessly; sample -1 is the start pose.
    double sample_row(int k) const { return cycle_start_row + k * (cycle_end_row - cycle_start_row) / frames; }
    // Seconds between two samples, to the nanosecond: far finer than any capture, and written without the float
    // noise of the product (0.0083333 x 131 / 24 is 0.045485929, not 0.045485929166666664).
    double frame_time(const Clip& clip) const {
        return std::round(clip.frame_time * (cycle_end_row - cycle_start_row) / frames * 1e9) / 1e9;
    }
};

// The spec's channels over its cycle, resampled to F frames by linear interpolation between rows; the start pose
// is sample -1. A missing joint or channel, or a cycle outside the clip, is an InputError naming it.
Reference extract_reference(const Clip& clip, const ReferenceSpec& spec = {});

// The spec's channels at sample F, the cycle's end row (the next cycle's first sample), unwrapped as
// extract_reference unwraps them: where the cycle's last frame steps to. Errors as extract_reference's.
std::vector<float> cycle_end_pose(const Clip& clip, const ReferenceSpec& spec = {});

// Rotation channels (names ending in "rotation") made continuous from the start pose through the frames, so no
// increment steps the long way round +-180 degrees; for references read from CSV.
void unwrap_rotations(Reference& reference);

// A clip of the spec's F frames at the resampled frame time, on the original skeleton: every channel resampled
// from the original over the cycle, then the learned channels replaced by their learned values. It plays in any
// BVH viewer.
Clip apply_learned(const Clip& original, const ReferenceSpec& spec, const Reference& learned);

// The learned cycle on the original skeleton at the source's frame rate, so a viewer plays it at the true speed:
// round(end - start) rows (the source's frame time, stretched to fit a fractional cycle), every channel resampled
// from the original as above, the learned channels interpolated between the learned frames, the last frame's
// towards frame 0 + `displacement` (per learned channel: where a looped playback goes next, motion/loop.hpp).
Clip apply_learned_at_source_rate(const Clip& original, const ReferenceSpec& spec, const Reference& learned,
                                  const std::vector<float>& displacement);

// The CSV reference format, comma-separated, one line each:
//   line 1      the T channel names, e.g. Hips.Zposition,Hips.Yposition,LeftUpLeg.Xrotation
//   line 2      the start pose: T numbers
//   lines 3...  the F frames: T numbers each (at least one frame)
// LF or CRLF; blank lines are skipped. Errors name the line.
// Within TextLimits, and at most kMaxBvhMotionValues numbers.
Reference read_reference_csv(std::istream& in, const TextLimits& limits = {});
Reference read_reference_csv_file(const std::string& path);
void write_reference_csv(std::ostream& out, const Reference& reference);
// Temporary name, then rename, as write_bvh_file.
void write_reference_csv_file(const std::string& path, const Reference& reference);

}  // namespace pe::motion
