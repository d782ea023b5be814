// What every popengine checkpoint shares (host/ga/checkpoint, host/ql/checkpoint): a binary payload built with
// Writer and read back with Reader, framed by a header and written atomically.
//
// File format (little-endian): an 8-byte magic naming the kind, a u32 version, a u32 of zero, the u64 payload
// length and the FNV-1a 64 hash of the payload, then the payload. Files are written to a temporary name, fsynced
// and renamed.
#pragma once
#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "motion/reference.hpp"

namespace pe::checkpoint {

// Names one kind of checkpoint in its file and in every message about it.
struct Format {
    const char* command;    // the messages' prefix: "ga"
    const char* kind;       // "GA": "not a popengine GA checkpoint"
    char magic[8];
    std::uint32_t version;
};

std::uint64_t fnv1a64(const char* data, std::size_t bytes);

// Numbers are stored as their bytes in memory: the format is little-endian on every machine that builds this.
class Writer {
public:
    template <typename T>
    void put(T value) {
        static_assert(std::is_trivially_copyable_v<T>);
        bytes_.append(reinterpret_cast<const char*>(&value), sizeof(T));
    }
    template <typename T>
    void put_vector(const std::vector<T>& values) {
        put(std::uint64_t(values.size()));
        if (!values.empty()) bytes_.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
    }
    void put_string(const std::string& text) {
        put(std::uint64_t(text.size()));
        bytes_ += text;
    }
    const std::string& bytes() const { return bytes_; }

private:
    std::string bytes_;
};

// Every read is bounds-checked: a checkpoint that passes its checksum but is inconsistent is still refused.
class Reader {
public:
    Reader(const Format& format, const std::string& path, const char* data, std::size_t bytes)
        : format_(format), path_(path), data_(data), left_(bytes) {}

    template <typename T>
    T get() {
        T value;
        std::memcpy(&value, take(sizeof(T)), sizeof(T));
        return value;
    }
    template <typename T>
    std::vector<T> get_vector() {
        const auto count = get<std::uint64_t>();
        if (count > left_ / sizeof(T)) malformed();
        std::vector<T> values(count);
        const char* bytes = take(count * sizeof(T));
        if (count > 0) std::memcpy(values.data(), bytes, count * sizeof(T));   // an empty vector's data() may be null
        return values;
    }
    bool at_end() const { return left_ == 0; }
    [[noreturn]] void malformed() const;

private:
    const char* take(std::size_t bytes) {
        if (bytes > left_) malformed();
        const char* at = data_;
        data_ += bytes;
        left_ -= bytes;
        return at;
    }
    const Format& format_;
    const std::string& path_;
    const char* data_;
    std::size_t left_;
};

// A reference motion into a fingerprint: its frames, channel names, start pose and values.
void put_reference(Writer& out, const motion::Reference& reference);

// Atomic: a temporary file in the same folder, fsynced, renamed over `path`. Throws InputError where the file
// cannot be written.
void write_file(const std::string& path, const Format& format, const std::string& payload);

// Why `path` cannot be a checkpoint ("no such file", "it is a FIFO, not a checkpoint file"), or nothing.
std::optional<std::string> not_a_checkpoint_file(const std::string& path);

// The payload of a checkpoint file, its header checked before the payload is read. Throws InputError naming
// the file and the problem: unreadable or no regular file, not this kind of checkpoint, another version,
// truncated or corrupt (checksum).
std::string read_payload(const std::string& path, const Format& format);

}  // namespace pe::checkpoint
