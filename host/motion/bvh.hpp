// BVH motion files (Biovision Hierarchy): a skeleton of joints with offsets and channels, then one row of channel
// values per frame. The reader accepts any channel order, 1 to 6 of the X/Y/Z position/rotation channels per joint,
// End Sites, CRLF or LF, tabs or spaces; any problem is a pe::InputError naming the line and what was expected.
#pragma once
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec3.hpp>

namespace pe::motion {

enum class Channel : std::uint8_t { Xposition, Yposition, Zposition, Xrotation, Yrotation, Zrotation };

std::string_view channel_name(Channel channel);

struct Joint {
    std::string name;                // empty for an End Site
    int parent = -1;                 // index into Clip::joints; -1 for the ROOT
    glm::vec3 offset{0.0f};          // from the parent joint, in the file's units
    std::vector<Channel> channels;   // in file order; empty for an End Site
    bool end_site = false;
};

struct Clip {
    std::vector<Joint> joints;       // file order: every parent comes before its children
    double frame_time = 0.0;         // seconds per frame
    std::uint32_t frame_count = 0;
    // frame_count rows of channel_count() values, frame-major, each row in the joints' file order. Rows are
    // 0-based; for the CMU conversions row 0 is an artificial T-pose.
    std::vector<float> motion;

    std::uint32_t channel_count() const;
    // The column of joint.channel in a motion row, or -1 where the joint or its channel does not exist.
    int channel_index(std::string_view joint, std::string_view channel) const;
    float value(std::uint32_t row, std::uint32_t column) const { return motion[std::size_t(row) * channel_count() + column]; }
};

// Whatever is read beyond these is rejected before it is stored, so no input allocates without bound.
inline constexpr std::size_t kMaxBvhJoints = 4096;              // End Sites included
inline constexpr std::uint64_t kMaxBvhMotionValues = 1ull << 27;   // Frames x channels: 512 MiB of floats

// The caps every text reader (BVH, reference CSV) applies while it reads, so an endless or binary input
// (/dev/zero, a FIFO) stops with an InputError naming the cap, holding at most one line in memory.
struct TextLimits {
    std::size_t line_bytes = std::size_t(1) << 20;    // 1 MiB: a row of 4096 joints x 6 channels at 40 bytes a value
    std::size_t word_bytes = std::size_t(1) << 10;    // 1 KiB: a name or a number
    std::uint64_t file_bytes = std::uint64_t(1) << 30;   // 1 GiB: kMaxBvhMotionValues at 8 bytes a value
};

// Lines numbered from 1, without their line ending (LF or CRLF), within TextLimits.
class TextLines {
public:
    TextLines(std::istream& in, const TextLimits& limits) : in_(in), limits_(limits) {}
    bool next();
    const std::string& text() const { return line_; }
    std::uint64_t number() const { return number_; }
    // Where an error at the end of input points: the line after the last one.
    std::uint64_t end_number() const { return number_ + 1; }
    // A word of the current line over the word cap is an InputError naming the line and the cap.
    void check_word(std::string_view word) const;

private:
    std::istream& in_;
    TextLimits limits_;
    std::string line_;
    std::uint64_t number_ = 0;
    std::uint64_t bytes_read_ = 0;
};

Clip read_bvh(std::istream& in, const TextLimits& limits = {});
Clip read_bvh_file(const std::string& path);

// Values are written in the shortest form that reads back to the same float, so read -> write -> read is exact.
// A clip that could not be read back (names with spaces, a wrong number of motion values, non-finite values)
// is an InputError.
void write_bvh(std::ostream& out, const Clip& clip);
// Writes to a temporary name in the same folder, then renames it over `path`: a failure never leaves a
// half-written file behind. An unwritable folder is an InputError naming the path.
void write_bvh_file(const std::string& path, const Clip& clip);

// Shared by the motion file formats and the CLI's result files: the text `write` makes, written through a
// temporary file renamed over `path` (pe::write_file_atomically); nothing is created when `write` throws.
void write_file_atomically(const std::string& path, const std::function<void(std::ostream&)>& write);
// A whole word as a finite float (a leading '+' allowed), or nothing; locale-independent.
std::optional<float> parse_float(std::string_view word);
// The shortest text that reads back to the same value.
void append_number(std::string& text, float value);
void append_number(std::string& text, double value);

}  // namespace pe::motion
