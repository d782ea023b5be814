#include "bvh.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <istream>
#include <optional>
#include <ostream>
#include <set>
#include <sstream>
#include <system_error>

#include "../errors.hpp"
#include "../temporary_files.hpp"

namespace pe::motion {

namespace {

constexpr std::array<Channel, 6> kAllChannels{Channel::Xposition, Channel::Yposition, Channel::Zposition,
                                              Channel::Xrotation, Channel::Yrotation, Channel::Zrotation};

std::optional<Channel> channel_from_name(std::string_view name) {
    for (Channel channel : kAllChannels)
        if (channel_name(channel) == name) return channel;
    return std::nullopt;
}

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

std::string_view skip_blanks(std::string_view text) {
    std::size_t i = 0;
    while (i < text.size() && is_blank(text[i])) ++i;
    return text.substr(i);
}

// A word quoted for an error message; fuzzed or binary input can make words arbitrarily long.
std::string shown(std::string_view word) {
    constexpr std::size_t kShown = 40;
    std::string text(1, '\'');
    text.append(word.substr(0, kShown)).append(word.size() > kShown ? "...'" : "'");
    return text;
}

// std::from_chars takes no leading '+', which some writers emit; nan and inf are no motion.
template <typename Number>
std::optional<Number> parse_finite(std::string_view word) {
    if (word.size() > 1 && word[0] == '+' && word[1] != '-') word.remove_prefix(1);
    Number value = 0;
    const auto [end, error] = std::from_chars(word.data(), word.data() + word.size(), value);
    if (error != std::errc() || end != word.data() + word.size() || !std::isfinite(value)) return std::nullopt;
    return value;
}

template <typename Number>
void append_shortest(std::string& text, Number value) {
    std::array<char, 32> buffer;
    const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
    text.append(buffer.data(), result.ptr);
}

std::optional<std::uint64_t> parse_count(std::string_view word) {
    std::uint64_t value = 0;
    const auto [end, error] = std::from_chars(word.data(), word.data() + word.size(), value);
    if (error != std::errc() || end != word.data() + word.size()) return std::nullopt;
    return value;
}

struct Word {
    std::string text;
    std::uint64_t line = 0;
    bool end_of_input = false;
};

// The whitespace-separated words of the HIERARCHY, each with its line.
class Words {
public:
    explicit Words(TextLines& lines) : lines_(lines) {}

    Word next() {
        for (rest_ = skip_blanks(rest_); rest_.empty(); rest_ = skip_blanks(rest_)) {
            if (!lines_.next()) return Word{"", lines_.end_number(), true};
            rest_ = lines_.text();
        }
        std::size_t length = 0;
        while (length < rest_.size() && !is_blank(rest_[length])) ++length;
        lines_.check_word(rest_.substr(0, length));
        Word word{std::string(rest_.substr(0, length)), lines_.number(), false};
        rest_.remove_prefix(length);
        return word;
    }
    // What follows the last word on its line.
    std::string_view rest_of_line() const { return skip_blanks(rest_); }

private:
    TextLines& lines_;
    std::string_view rest_;
};

class BvhParser {
public:
    BvhParser(std::istream& in, const TextLimits& limits) : lines_(in, limits), words_(lines_) {}

    Clip parse() {
        read_hierarchy();
        read_motion();
        return std::move(clip_);
    }

private:
    [[noreturn]] static void fail(std::uint64_t line, const std::string& what) {
        throw InputError("line " + std::to_string(line) + ": " + what);
    }
    [[noreturn]] static void fail_expected(const Word& got, const std::string& expected) {
        fail(got.line, "expected " + expected + ", got " + (got.end_of_input ? "end of input" : shown(got.text)));
    }

    void expect(std::string_view keyword, const std::string& where) {
        const Word word = words_.next();
        if (word.text != keyword) fail_expected(word, shown(keyword) + " " + where);
    }

    float expect_float(const std::string& what) {
        const Word word = words_.next();
        const std::optional<float> value = word.end_of_input ? std::nullopt : parse_float(word.text);
        if (!value) fail_expected(word, what);
        return *value;
    }

    std::string describe(int joint) const {
        const Joint& j = clip_.joints[joint];
        return j.end_site ? "the End Site of " + clip_.joints[j.parent].name : j.name;
    }

    void read_hierarchy() {
        expect("HIERARCHY", "at the start of a BVH file");
        expect("ROOT", "after HIERARCHY");
        std::vector<int> open{read_joint(-1, "ROOT")};   // joints whose '}' is still to come, innermost last
        while (!open.empty()) {
            const Word word = words_.next();
            if (word.text == "JOINT") {
                open.push_back(read_joint(open.back(), "JOINT"));
            } else if (word.text == "End") {
                read_end_site(open.back());
            } else if (word.text == "}") {
                open.pop_back();
            } else {
                fail_expected(word, "JOINT, End Site or '}' in " + describe(open.back()));
            }
        }
    }

    int add_joint(Joint joint, std::uint64_t line) {
        if (clip_.joints.size() >= kMaxBvhJoints)
            fail(line, "more than " + std::to_string(kMaxBvhJoints) + " joints and End Sites");
        clip_.joints.push_back(std::move(joint));
        return static_cast<int>(clip_.joints.size()) - 1;
    }

    int read_joint(int parent, const std::string& keyword) {
        const Word name = words_.next();
        if (name.end_of_input || name.text == "{" || name.text == "}")
            fail_expected(name, "a joint name after " + keyword);
        if (!names_.insert(name.text).second) fail(name.line, "a second joint named " + shown(name.text));
        const std::string where = keyword + " " + name.text;
        Joint joint;
        joint.name = name.text;
        joint.parent = parent;
        expect("{", "after " + where);
        expect("OFFSET", "in " + where);
        for (int axis = 0; axis < 3; ++axis) joint.offset[axis] = expect_float("a number in the OFFSET of " + where);
        read_channels(joint, where);
        return add_joint(std::move(joint), name.line);
    }

    void read_channels(Joint& joint, const std::string& where) {
        expect("CHANNELS", "after the OFFSET of " + where);
        const Word count_word = words_.next();
        const std::optional<std::uint64_t> count = count_word.end_of_input ? std::nullopt : parse_count(count_word.text);
        if (!count || *count < 1 || *count > kAllChannels.size())
            fail_expected(count_word, "a channel count from 1 to 6 after CHANNELS in " + where);
        for (std::uint64_t i = 0; i < *count; ++i) {
            const Word word = words_.next();
            const std::optional<Channel> channel = word.end_of_input ? std::nullopt : channel_from_name(word.text);
            if (!channel)
                fail_expected(word, "a channel name (Xposition ... Zrotation) in the CHANNELS of " + where);
            for (Channel seen : joint.channels)
                if (seen == *channel) fail(word.line, where + " lists " + shown(word.text) + " twice");
            joint.channels.push_back(*channel);
        }
    }

    void read_end_site(int parent) {
        const std::string where = "the End Site of " + describe(parent);
        expect("Site", "after End in " + describe(parent));
        const std::uint64_t line = lines_.number();
        Joint site;
        site.parent = parent;
        site.end_site = true;
        expect("{", "after End Site in " + describe(parent));
        expect("OFFSET", "in " + where);
        for (int axis = 0; axis < 3; ++axis) site.offset[axis] = expect_float("a number in the OFFSET of " + where);
        expect("}", "closing " + where + " (an End Site has only an OFFSET)");
        add_joint(std::move(site), line);
    }

    void read_motion() {
        expect("MOTION", "after the hierarchy");
        expect("Frames:", "after MOTION");
        const Word frames_word = words_.next();
        const std::optional<std::uint64_t> frames = frames_word.end_of_input ? std::nullopt : parse_count(frames_word.text);
        if (!frames) fail_expected(frames_word, "a frame count after Frames:");
        const std::uint64_t channels = clip_.channel_count();
        if (*frames > kMaxBvhMotionValues / channels)
            fail(frames_word.line, "Frames: " + std::to_string(*frames) + " x " + std::to_string(channels) +
                                       " channels is more than the " + std::to_string(kMaxBvhMotionValues) +
                                       " motion values a BVH file may hold");
        clip_.frame_count = static_cast<std::uint32_t>(*frames);
        expect("Frame", "after the Frames: line");
        expect("Time:", "after Frame");
        const Word time_word = words_.next();
        const std::optional<double> time = time_word.end_of_input ? std::nullopt : parse_finite<double>(time_word.text);
        if (!time || *time <= 0.0) fail_expected(time_word, "a positive number of seconds after Frame Time:");
        clip_.frame_time = *time;
        if (!words_.rest_of_line().empty())
            fail(time_word.line, "expected the end of the line after Frame Time, got " + shown(words_.rest_of_line()));
        read_rows(static_cast<std::uint32_t>(channels));
    }

    bool next_nonblank_line() {
        while (lines_.next())
            if (!skip_blanks(lines_.text()).empty()) return true;
        return false;
    }

    // The rows are stored as they are read, so a Frames: count larger than what follows never allocates for
    // rows that are not there.
    void read_rows(std::uint32_t channels) {
        const std::string of_frames = " of Frames: " + std::to_string(clip_.frame_count);
        for (std::uint32_t row = 0; row < clip_.frame_count; ++row) {
            if (!next_nonblank_line())
                fail(lines_.end_number(), "expected MOTION row " + std::to_string(row) + of_frames +
                                              " (rows count from 0), got end of input");
            std::string_view rest = skip_blanks(lines_.text());
            std::uint32_t values = 0;
            while (!rest.empty()) {
                std::size_t length = 0;
                while (length < rest.size() && !is_blank(rest[length])) ++length;
                const std::string_view word = rest.substr(0, length);
                lines_.check_word(word);
                if (values == channels)
                    fail(lines_.number(), "MOTION row " + std::to_string(row) + " has more than " +
                                              std::to_string(channels) + " values (one per channel)");
                const std::optional<float> value = parse_float(word);
                if (!value)
                    fail(lines_.number(), "expected a number for value " + std::to_string(values) + " of MOTION row " +
                                              std::to_string(row) + ", got " + shown(word));
                clip_.motion.push_back(*value);
                ++values;
                rest = skip_blanks(rest.substr(length));
            }
            if (values < channels)
                fail(lines_.number(), "MOTION row " + std::to_string(row) + " has " + std::to_string(values) +
                                          " values, expected " + std::to_string(channels) + " (one per channel)");
        }
        if (next_nonblank_line())
            fail(lines_.number(), "more MOTION rows than Frames: " + std::to_string(clip_.frame_count));
    }

    TextLines lines_;
    Words words_;
    Clip clip_;
    std::set<std::string> names_;
};

bool writable_name(const std::string& name) {
    if (name.empty() || name == "{" || name == "}") return false;
    for (char c : name)
        if (is_blank(c) || c == '\n') return false;
    return true;
}

// Everything read_bvh would reject in what write_bvh is about to write.
void check_writable(const Clip& clip) {
    if (clip.joints.empty() || clip.joints[0].parent != -1 || clip.joints[0].end_site)
        throw InputError("BVH output: the first joint must be the ROOT");
    if (clip.joints.size() > kMaxBvhJoints)
        throw InputError("BVH output: more than " + std::to_string(kMaxBvhJoints) + " joints and End Sites");
    std::set<std::string> names;
    for (std::size_t i = 0; i < clip.joints.size(); ++i) {
        const Joint& joint = clip.joints[i];
        if (i > 0 && (joint.parent < 0 || std::size_t(joint.parent) >= i || clip.joints[joint.parent].end_site))
            throw InputError("BVH output: joint " + std::to_string(i) + " has no valid parent before it");
        for (int axis = 0; axis < 3; ++axis)
            if (!std::isfinite(joint.offset[axis]))
                throw InputError("BVH output: joint " + std::to_string(i) + " has a non-finite offset");
        if (joint.end_site) {
            if (!joint.channels.empty()) throw InputError("BVH output: an End Site cannot have channels");
            continue;
        }
        if (!writable_name(joint.name) || !names.insert(joint.name).second)
            throw InputError("BVH output: joint name " + shown(joint.name) + " is empty, repeated or has spaces");
        if (joint.channels.empty() || joint.channels.size() > kAllChannels.size())
            throw InputError("BVH output: " + joint.name + " needs 1 to 6 channels");
        for (std::size_t a = 0; a < joint.channels.size(); ++a)
            for (std::size_t b = a + 1; b < joint.channels.size(); ++b)
                if (joint.channels[a] == joint.channels[b])
                    throw InputError("BVH output: " + joint.name + " lists a channel twice");
    }
    if (clip.motion.size() > kMaxBvhMotionValues)
        throw InputError("BVH output: more than " + std::to_string(kMaxBvhMotionValues) + " motion values");
    if (clip.motion.size() != std::uint64_t(clip.frame_count) * clip.channel_count())
        throw InputError("BVH output: " + std::to_string(clip.motion.size()) + " motion values for " +
                         std::to_string(clip.frame_count) + " frames of " + std::to_string(clip.channel_count()) +
                         " channels");
    if (!(clip.frame_time > 0.0) || !std::isfinite(clip.frame_time))
        throw InputError("BVH output: the frame time must be a positive number");
    for (float value : clip.motion)
        if (!std::isfinite(value)) throw InputError("BVH output: a motion value is not finite");
}

}  // namespace

std::optional<float> parse_float(std::string_view word) { return parse_finite<float>(word); }

void append_number(std::string& text, float value) { append_shortest(text, value); }
void append_number(std::string& text, double value) { append_shortest(text, value); }

std::string_view channel_name(Channel channel) {
    switch (channel) {
        case Channel::Xposition: return "Xposition";
        case Channel::Yposition: return "Yposition";
        case Channel::Zposition: return "Zposition";
        case Channel::Xrotation: return "Xrotation";
        case Channel::Yrotation: return "Yrotation";
        case Channel::Zrotation: return "Zrotation";
    }
    return "?";
}

std::uint32_t Clip::channel_count() const {
    std::size_t count = 0;
    for (const Joint& joint : joints) count += joint.channels.size();
    return static_cast<std::uint32_t>(count);
}

int Clip::channel_index(std::string_view joint, std::string_view channel) const {
    int column = 0;
    for (const Joint& j : joints) {
        if (!j.end_site && j.name == joint)
            for (std::size_t c = 0; c < j.channels.size(); ++c)
                if (channel_name(j.channels[c]) == channel) return column + static_cast<int>(c);
        column += static_cast<int>(j.channels.size());
    }
    return -1;
}

bool TextLines::next() {
    std::streambuf& source = *in_.rdbuf();
    line_.clear();
    bool any = false;
    for (int c = source.sbumpc(); c != std::char_traits<char>::eof(); c = source.sbumpc()) {
        any = true;
        if (++bytes_read_ > limits_.file_bytes)
            throw InputError("line " + std::to_string(number_ + 1) + ": the input goes on past " +
                             std::to_string(limits_.file_bytes) + " bytes, the most a motion file may hold");
        if (c == '\n') break;
        if (line_.size() == limits_.line_bytes)
            throw InputError("line " + std::to_string(number_ + 1) + " is longer than " +
                             std::to_string(limits_.line_bytes) + " bytes, the most a line of a motion file may hold");
        line_.push_back(char(c));
    }
    if (!any) return false;
    ++number_;
    if (!line_.empty() && line_.back() == '\r') line_.pop_back();
    return true;
}

void TextLines::check_word(std::string_view word) const {
    if (word.size() > limits_.word_bytes)
        throw InputError("line " + std::to_string(number_) + ": the word " + shown(word) + " is longer than " +
                         std::to_string(limits_.word_bytes) + " bytes, the most a name or number may have");
}

Clip read_bvh(std::istream& in, const TextLimits& limits) { return BvhParser(in, limits).parse(); }

Clip read_bvh_file(const std::string& path) {
    std::error_code error;
    if (std::filesystem::is_directory(path, error)) throw InputError("cannot read BVH file " + path + ": it is a folder");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError("cannot open BVH file " + path);
    try {
        return read_bvh(in);
    } catch (const InputError& error) {
        throw InputError(path + ": " + error.what());
    }
}

void write_bvh(std::ostream& out, const Clip& clip) {
    check_writable(clip);
    std::string text = "HIERARCHY\n";
    std::vector<int> open;   // joints whose '}' is still to be written, innermost last
    const auto close_until = [&](int parent) {
        while (!open.empty() && open.back() != parent) {
            open.pop_back();
            text.append(open.size(), '\t').append("}\n");
        }
    };
    for (std::size_t i = 0; i < clip.joints.size(); ++i) {
        const Joint& joint = clip.joints[i];
        close_until(joint.parent);
        const std::string indent(open.size(), '\t');
        text += indent + (joint.end_site ? "End Site" : (i == 0 ? "ROOT " : "JOINT ") + joint.name) + "\n";
        text += indent + "{\n" + indent + "\tOFFSET";
        for (int axis = 0; axis < 3; ++axis) {
            text += ' ';
            append_number(text, joint.offset[axis]);
        }
        text += '\n';
        if (joint.end_site) {
            text += indent + "}\n";
            continue;
        }
        text += indent + "\tCHANNELS " + std::to_string(joint.channels.size());
        for (Channel channel : joint.channels) {
            text += ' ';
            text += channel_name(channel);
        }
        text += '\n';
        open.push_back(static_cast<int>(i));
    }
    close_until(-1);
    text += "MOTION\nFrames: " + std::to_string(clip.frame_count) + "\nFrame Time: ";
    append_number(text, clip.frame_time);
    text += '\n';
    out << text;
    const std::uint32_t channels = clip.channel_count();
    std::string row;
    for (std::uint32_t frame = 0; frame < clip.frame_count; ++frame) {
        row.clear();
        for (std::uint32_t c = 0; c < channels; ++c) {
            if (c > 0) row += ' ';
            append_number(row, clip.motion[std::size_t(frame) * channels + c]);
        }
        row += '\n';
        out << row;
    }
}

void write_bvh_file(const std::string& path, const Clip& clip) {
    check_writable(clip);   // before a temporary file exists
    write_file_atomically(path, [&](std::ostream& out) { write_bvh(out, clip); });
}

void write_file_atomically(const std::string& path, const std::function<void(std::ostream&)>& write) {
    std::ostringstream text;
    write(text);
    const std::string_view pieces[] = {text.view()};
    pe::write_file_atomically(path, pieces, Durability::unsynced);
}

}  // namespace pe::motion
