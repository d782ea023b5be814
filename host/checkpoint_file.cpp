#include "checkpoint_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <bit>
#include <cerrno>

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

std::optional<std::string> not_a_checkpoint_file(const std::string& path) {
    struct stat status {};
    if (::stat(path.c_str(), &status) != 0) return errno == ENOENT ? "no such file" : std::strerror(errno);
    if (!S_ISREG(status.st_mode)) return "it is " + file_type_name(status.st_mode) + ", not a checkpoint file";
    return std::nullopt;
}

namespace {

// Reads exactly `bytes` into `into`, or says why not.
bool read_exactly(int fd, char* into, std::size_t bytes) {
    while (bytes > 0) {
        const ssize_t got = ::read(fd, into, bytes);
        if (got < 0 && errno == EINTR) continue;
        if (got <= 0) return false;
        into += got;
        bytes -= std::size_t(got);
    }
    return true;
}

// The open file, closed on every way out.
struct File {
    int fd;
    ~File() {
        if (fd >= 0) ::close(fd);
    }
};

}  // namespace

// Bounded: the header is read and checked first, and the payload only up to the size it states, which the
// file's own size must match; a FIFO or device is refused before a byte is read (O_NONBLOCK: opening a FIFO
// does not wait for a writer).
std::string read_payload(const std::string& path, const Format& format) {
    const std::string prefix = std::string(format.command) + ": ";
    const File file{::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC)};
    struct stat status {};
    if (file.fd < 0 || ::fstat(file.fd, &status) != 0)
        throw InputError(prefix + "cannot read the checkpoint " + path + ": " + std::strerror(errno));
    if (!S_ISREG(status.st_mode))
        throw InputError(prefix + "cannot read the checkpoint " + path + ": it is " + file_type_name(status.st_mode) +
                         ", not a checkpoint file");
    const std::uint64_t file_bytes = std::uint64_t(status.st_size);
    char head[kHeaderBytes];
    if (file_bytes < kHeaderBytes || !read_exactly(file.fd, head, kHeaderBytes) ||
        std::memcmp(head, format.magic, sizeof(format.magic)) != 0) {
        throw InputError(prefix + path + " is not a popengine " + format.kind + " checkpoint");
    }
    Reader header(format, path, head + sizeof(format.magic), kHeaderBytes - sizeof(format.magic));
    const auto version = header.get<std::uint32_t>();
    header.get<std::uint32_t>();
    const auto payload_bytes = header.get<std::uint64_t>();
    const auto checksum = header.get<std::uint64_t>();
    if (version != format.version) {
        throw InputError(prefix + "the checkpoint " + path + " has format version " + std::to_string(version) +
                         "; this popengine reads version " + std::to_string(format.version));
    }
    if (payload_bytes != file_bytes - kHeaderBytes) {
        throw InputError(prefix + "the checkpoint " + path + " is truncated or extended: its header announces " +
                         std::to_string(payload_bytes) + " payload bytes, the file holds " +
                         std::to_string(file_bytes - kHeaderBytes));
    }
    std::string payload(payload_bytes, '\0');
    if (!read_exactly(file.fd, payload.data(), payload.size()))
        throw InputError(prefix + "the checkpoint " + path + " changed while it was read");
    if (fnv1a64(payload.data(), payload.size()) != checksum) {
        throw InputError(prefix + "the checkpoint " + path + " is corrupt: its checksum does not match its contents");
    }
    return payload;
}

}  // namespace pe::checkpoint
