#include "reference.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <istream>
#include <ostream>

#include "../errors.hpp"
#include "gait.hpp"

namespace pe::motion {

float Reference::largest_increment() const {
    float largest = 0.0f;
    for (std::uint32_t t = 0; t < transforms(); ++t) largest = std::max(largest, largest_increment(t));
    return largest;
}

float Reference::largest_increment(std::uint32_t transform) const {
    float largest = 0.0f;
    for (std::uint32_t f = 0; f < frames; ++f) largest = std::max(largest, std::abs(increment(f, transform)));
    return largest;
}

namespace {

std::string row_text(double row) {
    std::string text;
    append_number(text, row);
    return text;
}

// The motion column of "Joint.Channel"; a name that is not there is reported with what is.
std::uint32_t column_of(const Clip& clip, const std::string& qualified) {
    const std::size_t dot = qualified.rfind('.');
    if (dot == std::string::npos)
        throw InputError("channel '" + qualified + "' is not of the form Joint.Channel (e.g. Hips.Zposition)");
    const std::string joint = qualified.substr(0, dot);
    const std::string channel = qualified.substr(dot + 1);
    const int column = clip.channel_index(joint, channel);
    if (column >= 0) return static_cast<std::uint32_t>(column);
    const auto named = std::find_if(clip.joints.begin(), clip.joints.end(),
                                    [&](const Joint& j) { return !j.end_site && j.name == joint; });
    if (named == clip.joints.end()) {
        std::string joints;
        for (const Joint& j : clip.joints)
            if (!j.end_site) joints += " " + j.name;
        throw InputError("no joint '" + joint + "' (for " + qualified + ") in the BVH clip; its joints:" + joints);
    }
    std::string channels;
    for (Channel c : named->channels) {
        channels += ' ';
        channels += channel_name(c);
    }
    throw InputError("joint " + joint + " has no channel '" + channel + "' (for " + qualified + "); its channels:" +
                     channels);
}

std::vector<std::uint32_t> columns_of(const Clip& clip, const std::vector<std::string>& channels) {
    std::vector<std::uint32_t> columns;
    for (const std::string& channel : channels) columns.push_back(column_of(clip, channel));
    return columns;
}

// Every sample from k = -1 (the start pose) to F-1 must fall on motion rows of the clip.
void check_cycle(const Clip& clip, const ReferenceSpec& spec) {
    if (spec.frames == 0) throw InputError("the reference needs at least one frame");
    if (spec.channels.empty()) throw InputError("the reference needs at least one channel");
    const double start = spec.cycle_start_row;
    const double end = spec.cycle_end_row;
    const std::string range = "the cycle rows " + row_text(start) + " to " + row_text(end);
    if (!std::isfinite(start) || !std::isfinite(end) || !(start < end))
        throw InputError(range + " are not an increasing range");
    const double first_row = spec.drop_first_row ? 1 : 0;
    const std::string clip_rows = "the clip's " + std::to_string(clip.frame_count) + " rows (0 to " +
                                  std::to_string(std::int64_t(clip.frame_count) - 1) +
                                  (spec.drop_first_row ? ", row 0 dropped as the T-pose)" : ")");
    if (start < first_row || end > double(clip.frame_count) - 1)
        throw InputError(range + " do not lie inside " + clip_rows);
    if (spec.sample_row(-1) < first_row)
        throw InputError("the start pose, one sample step before the cycle at row " + row_text(spec.sample_row(-1)) +
                         ", does not lie inside " + clip_rows);
}

// A column's values over every row, rotation columns unwrapped from the first motion row on (so a hip that
// crosses +-180 degrees each stride is continuous and resampled the short way round, not through 0). The values
// are not wrapped back: a BVH viewer reads 190 degrees as -170.
std::vector<float> column_values(const Clip& clip, const ReferenceSpec& spec, std::uint32_t column) {
    const std::uint32_t row_width = clip.channel_count();
    std::vector<float> values;
    values.reserve(clip.frame_count);
    for (std::uint32_t row = 0; row < clip.frame_count; ++row) values.push_back(clip.motion[std::size_t(row) * row_width + column]);
    std::uint32_t joint_first = 0;
    for (const Joint& joint : clip.joints) {
        const std::uint32_t count = std::uint32_t(joint.channels.size());
        if (column < joint_first + count) {
            if (joint.channels[column - joint_first] >= Channel::Xrotation && values.size() > 1) {
                std::vector<float> motion(values.begin() + (spec.drop_first_row ? 1 : 0), values.end());
                unwrap_degrees(motion);
                std::copy(motion.begin(), motion.end(), values.end() - std::ptrdiff_t(motion.size()));
            }
            break;
        }
        joint_first += count;
    }
    return values;
}

// Linear interpolation between the two rows around `row`. Interpolating Euler angles channel by channel is fine
// at these steps once unwrapped: samples are about five 120 Hz rows apart and the bundled walk's channels move
// at most ~31 degrees over such a step, so a slerp would differ by far less than capture noise.
float sample(const std::vector<float>& values, double row) {
    const auto below = static_cast<std::uint32_t>(std::floor(row));
    const double fraction = row - below;
    if (fraction == 0.0) return values[below];   // also keeps a sample on the last row from reading past it
    return static_cast<float>(values[below] + (double(values[below + 1]) - values[below]) * fraction);
}

bool is_blank_char(char c) { return c == ' ' || c == '\t'; }

// Fields between commas, without the blanks around them.
std::vector<std::string> split_fields(std::string_view line) {
    std::vector<std::string> fields;
    while (true) {
        const std::size_t comma = line.find(',');
        std::string_view field = line.substr(0, comma);
        while (!field.empty() && is_blank_char(field.front())) field.remove_prefix(1);
        while (!field.empty() && is_blank_char(field.back())) field.remove_suffix(1);
        fields.emplace_back(field);
        if (comma == std::string_view::npos) return fields;
        line.remove_prefix(comma + 1);
    }
}

void check_writable(const Reference& reference) {
    const std::size_t transforms = reference.channels.size();
    if (transforms == 0) throw InputError("reference CSV output: no channels");
    for (const std::string& name : reference.channels)
        if (name.empty() || name.find_first_of(",\r\n") != std::string::npos || is_blank_char(name.front()) ||
            is_blank_char(name.back()))
            throw InputError("reference CSV output: channel name '" + name + "' is empty or has a comma, "
                             "line break or surrounding blanks");
    if (reference.frames == 0 || reference.start.size() != transforms ||
        reference.values.size() != std::size_t(reference.frames) * transforms)
        throw InputError("reference CSV output: the start pose and frames do not match the channel count");
    for (float value : reference.values)
        if (!std::isfinite(value)) throw InputError("reference CSV output: a value is not finite");
    for (float value : reference.start)
        if (!std::isfinite(value)) throw InputError("reference CSV output: a start value is not finite");
}

void append_row(std::string& text, const float* values, std::size_t count) {
    for (std::size_t t = 0; t < count; ++t) {
        if (t > 0) text += ',';
        append_number(text, values[t]);
    }
    text += '\n';
}

}  // namespace

Reference extract_reference(const Clip& clip, const ReferenceSpec& spec) {
    check_cycle(clip, spec);
    const std::vector<std::uint32_t> columns = columns_of(clip, spec.channels);
    std::vector<std::vector<float>> values;
    for (std::uint32_t column : columns) values.push_back(column_values(clip, spec, column));
    Reference reference;
    reference.channels = spec.channels;
    reference.frames = spec.frames;
    for (const std::vector<float>& column : values) reference.start.push_back(sample(column, spec.sample_row(-1)));
    for (std::uint32_t k = 0; k < spec.frames; ++k)
        for (const std::vector<float>& column : values) reference.values.push_back(sample(column, spec.sample_row(int(k))));
    return reference;
}

std::vector<float> cycle_end_pose(const Clip& clip, const ReferenceSpec& spec) {
    check_cycle(clip, spec);
    std::vector<float> pose;
    for (std::uint32_t column : columns_of(clip, spec.channels))
        pose.push_back(sample(column_values(clip, spec, column), spec.sample_row(int(spec.frames))));
    return pose;
}

void unwrap_rotations(Reference& reference) {
    for (std::uint32_t t = 0; t < reference.transforms(); ++t) {
        const std::string& name = reference.channels[t];
        if (name.size() < 8 || name.compare(name.size() - 8, 8, "rotation") != 0) continue;
        std::vector<float> values = {reference.start[t]};
        for (std::uint32_t f = 0; f < reference.frames; ++f) values.push_back(reference.value(f, t));
        unwrap_degrees(values);
        reference.start[t] = values[0];
        for (std::uint32_t f = 0; f < reference.frames; ++f) reference.values[std::size_t(f) * reference.transforms() + t] = values[f + 1];
    }
}

Clip apply_learned(const Clip& original, const ReferenceSpec& spec, const Reference& learned) {
    check_cycle(original, spec);
    if (learned.frames != spec.frames || learned.values.size() != std::size_t(learned.frames) * learned.transforms())
        throw InputError("the learned motion has " + std::to_string(learned.frames) + " frames of " +
                         std::to_string(learned.transforms()) + " channels in " +
                         std::to_string(learned.values.size()) + " values; the reference has " +
                         std::to_string(spec.frames) + " frames");
    const std::vector<std::uint32_t> learned_columns = columns_of(original, learned.channels);
    const std::uint32_t row_width = original.channel_count();
    Clip clip;
    clip.joints = original.joints;
    clip.frame_time = spec.frame_time(original);
    clip.frame_count = spec.frames;
    clip.motion.resize(std::size_t(spec.frames) * row_width);
    for (std::uint32_t column = 0; column < row_width; ++column) {
        const std::vector<float> values = column_values(original, spec, column);
        for (std::uint32_t k = 0; k < spec.frames; ++k)
            clip.motion[std::size_t(k) * row_width + column] = sample(values, spec.sample_row(int(k)));
    }
    for (std::uint32_t k = 0; k < spec.frames; ++k)
        for (std::uint32_t t = 0; t < learned.transforms(); ++t)
            clip.motion[std::size_t(k) * row_width + learned_columns[t]] = learned.value(k, t);
    return clip;
}

Clip apply_learned_at_source_rate(const Clip& original, const ReferenceSpec& spec, const Reference& learned,
                                  const std::vector<float>& displacement) {
    Clip clip = apply_learned(original, spec, learned);   // checks the cycle and the learned frames
    if (displacement.size() != learned.transforms())
        throw InputError("the learned motion has " + std::to_string(learned.transforms()) + " channels and " +
                         std::to_string(displacement.size()) + " loop displacements");
    const double length = spec.cycle_end_row - spec.cycle_start_row;
    const auto rows = std::uint32_t(std::max(1.0, std::round(length)));
    const std::uint32_t row_width = original.channel_count();
    clip.frame_time = std::round(original.frame_time * length / rows * 1e9) / 1e9;
    clip.frame_count = rows;
    clip.motion.assign(std::size_t(rows) * row_width, 0.0f);
    for (std::uint32_t column = 0; column < row_width; ++column) {
        const std::vector<float> values = column_values(original, spec, column);
        for (std::uint32_t k = 0; k < rows; ++k)
            clip.motion[std::size_t(k) * row_width + column] = sample(values, spec.cycle_start_row + k * length / rows);
    }
    const std::vector<std::uint32_t> learned_columns = columns_of(original, learned.channels);
    for (std::uint32_t k = 0; k < rows; ++k) {
        const double at = double(k) * spec.frames / rows;   // in learned frames
        const auto below = std::uint32_t(at);
        for (std::uint32_t t = 0; t < learned.transforms(); ++t) {
            const double from = learned.value(below, t);
            const double to = below + 1 < spec.frames ? learned.value(below + 1, t) : learned.value(0, t) + displacement[t];
            clip.motion[std::size_t(k) * row_width + learned_columns[t]] = float(from + (to - from) * (at - below));
        }
    }
    return clip;
}

Reference read_reference_csv(std::istream& in, const TextLimits& limits) {
    Reference reference;
    TextLines lines(in, limits);
    while (lines.next()) {
        const std::string& line = lines.text();
        if (line.find_first_not_of(" \t") == std::string::npos) continue;
        const std::string at = "line " + std::to_string(lines.number()) + ": ";
        std::vector<std::string> fields = split_fields(line);
        for (const std::string& field : fields) lines.check_word(field);
        if (reference.start.size() + reference.values.size() + fields.size() > kMaxBvhMotionValues)
            throw InputError(at + "more than the " + std::to_string(kMaxBvhMotionValues) + " values a reference may hold");
        if (reference.channels.empty()) {
            for (const std::string& name : fields)
                if (name.empty()) throw InputError(at + "expected channel names separated by commas, got an empty name");
            reference.channels = std::move(fields);
            continue;
        }
        if (fields.size() != reference.channels.size())
            throw InputError(at + "expected " + std::to_string(reference.channels.size()) + " values (one per channel), got " +
                             std::to_string(fields.size()));
        std::vector<float>& row = reference.start.empty() ? reference.start : reference.values;
        for (const std::string& field : fields) {
            const std::optional<float> value = parse_float(field);
            if (!value) throw InputError(at + "expected a number, got '" + field.substr(0, 40) + "'");
            row.push_back(*value);
        }
        if (&row == &reference.values) ++reference.frames;
    }
    const std::string at_end = "line " + std::to_string(lines.end_number()) + ": ";
    if (reference.channels.empty()) throw InputError(at_end + "expected a header of channel names, got end of input");
    if (reference.frames == 0)
        throw InputError(at_end + "expected " + std::string(reference.start.empty() ? "the start pose and " : "") +
                         "at least one frame row, got end of input");
    return reference;
}

Reference read_reference_csv_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError("cannot open reference CSV file " + path);
    try {
        return read_reference_csv(in);
    } catch (const InputError& error) {
        throw InputError(path + ": " + error.what());
    }
}

void write_reference_csv(std::ostream& out, const Reference& reference) {
    check_writable(reference);
    std::string text;
    for (std::size_t t = 0; t < reference.channels.size(); ++t) {
        if (t > 0) text += ',';
        text += reference.channels[t];
    }
    text += '\n';
    append_row(text, reference.start.data(), reference.transforms());
    for (std::uint32_t f = 0; f < reference.frames; ++f)
        append_row(text, reference.values.data() + std::size_t(f) * reference.transforms(), reference.transforms());
    out << text;
}

void write_reference_csv_file(const std::string& path, const Reference& reference) {
    check_writable(reference);
    write_file_atomically(path, [&](std::ostream& out) { write_reference_csv(out, reference); });
}

}  // namespace pe::motion
