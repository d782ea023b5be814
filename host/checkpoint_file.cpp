#include "checkpoint_file.hpp"

#include <bit>
#include <cerrno>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "errors.hpp"
#include "temporary_files.hpp"

namespace pe::checkpoint {

void put_reference(Writer& out, const motion::Reference& reference) {
    out.put(reference.frames);
    out.put(std::uint64_t(reference.channels.size()));
    for (const std::string& channel : reference.channels) out.put_string(channel);
    out.put_vector(reference.start);
    out.put_vector(reference.values);
}
namespace {

static_assert(std::endian::native == std::endian::little);

constexpr std::size_t kHeaderBytes = 8 + 4 + 4 + 8 + 8;

}  // namespace

std::uint64_t fnv1a64(const char* data, std::size_t bytes) {
    std::uint64_t hash = 14695981039346656037ull;
    for (std::size_t i = 0; i < bytes; ++i) {
        hash ^= static_cast<unsigned char>(data[i]);
        hash *= 1099511628211ull;
    }
    return hash;
}

void Reader::malformed() const {
    throw InputError(std::string(format_.command) + ": the checkpoint " + path_ +
                     " is inconsistent with itself (written by another program?)");
}

void write_file(const std::string& path, const Format& format, const std::string& payload) {
    Writer header;
    for (char c : format.magic) header.put(c);
    header.put(format.version);
    header.put(std::uint32_t(0));
    header.put(std::uint64_t(payload.size()));
    header.put(fnv1a64(payload.data(), payload.size()));

    const std::string_view pieces[] = {header.bytes(), payload};
    try {
        write_file_atomically(path, pieces, Durability::synced);
    } catch (const InputError& error) {
        throw InputError(std::string(format.command) + ": " + error.what());
    }
}

std::string read_payload(const std::string& path, const Format& format) {
    const std::string prefix = std::string(format.command) + ": ";
    std::ifstream file(path, std::ios::binary);
    if (!file) throw InputError(prefix + "cannot read the checkpoint " + path + ": " + std::strerror(errno));
    std::string bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
    if (bytes.size() < kHeaderBytes || std::memcmp(bytes.data(), format.magic, sizeof(format.magic)) != 0) {
        throw InputError(prefix + path + " is not a popengine " + format.kind + " checkpoint");
    }
    Reader header(format, path, bytes.data() + sizeof(format.magic), kHeaderBytes - sizeof(format.magic));
    const auto version = header.get<std::uint32_t>();
    header.get<std::uint32_t>();
    const auto payload_bytes = header.get<std::uint64_t>();
    const auto checksum = header.get<std::uint64_t>();
    if (version != format.version) {
        throw InputError(prefix + "the checkpoint " + path + " has format version " + std::to_string(version) +
                         "; this popengine reads version " + std::to_string(format.version));
    }
    if (payload_bytes != bytes.size() - kHeaderBytes) {
        throw InputError(prefix + "the checkpoint " + path + " is truncated or extended: its header announces " +
                         std::to_string(payload_bytes) + " payload bytes, the file holds " +
                         std::to_string(bytes.size() - kHeaderBytes));
    }
    bytes.erase(0, kHeaderBytes);   // in place: a checkpoint's genes or tables may be large
    if (fnv1a64(bytes.data(), bytes.size()) != checksum) {
        throw InputError(prefix + "the checkpoint " + path + " is corrupt: its checksum does not match its contents");
    }
    return bytes;
}

}  // namespace pe::checkpoint
