#include "temporary_files.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "errors.hpp"

namespace pe {
namespace {

[[noreturn]] void cannot_write(const std::string& path, const std::string& why) {
    throw InputError("cannot write " + path + ": " + why);
}

void write_all(int fd, std::string_view bytes, const std::string& path) {
    while (!bytes.empty()) {
        const ssize_t written = ::write(fd, bytes.data(), bytes.size());
        if (written < 0 && errno == EINTR) continue;
        if (written <= 0) cannot_write(path, std::strerror(errno));
        bytes.remove_prefix(std::size_t(written));
    }
}

// The rename is durable once the folder's entry is on disk too.
void sync_folder_of(const std::string& path) {
    const std::filesystem::path folder = std::filesystem::absolute(path).parent_path();
    const int folder_fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (folder_fd >= 0) {
        ::fsync(folder_fd);
        ::close(folder_fd);
    }
}

}  // namespace

void write_file_atomically(const std::string& path, std::span<const std::string_view> pieces, Durability durability) {
    const std::string temporary = path + ".tmp" + std::to_string(::getpid());
    const std::lock_guard temporaries(temporary_files_mutex());
    const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) cannot_write(path, std::strerror(errno));
    try {
        for (std::string_view piece : pieces) write_all(fd, piece, path);
        if (durability == Durability::synced && ::fsync(fd) != 0) cannot_write(path, std::strerror(errno));
    } catch (...) {
        ::close(fd);
        ::unlink(temporary.c_str());
        throw;
    }
    if (::close(fd) != 0 || ::rename(temporary.c_str(), path.c_str()) != 0) {
        const std::string why = std::strerror(errno);
        ::unlink(temporary.c_str());
        cannot_write(path, why);
    }
    if (durability == Durability::synced) sync_folder_of(path);
}

}  // namespace pe
