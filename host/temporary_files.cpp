#include "temporary_files.hpp"

#include <fcntl.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <map>
#include <random>
#include <set>

#include "errors.hpp"

namespace pe {
namespace {

std::mutex& staging_names_mutex() {
    static std::mutex mutex;
    return mutex;
}
std::map<std::string, std::string>& staging_names() {
    static std::map<std::string, std::string> names;
    return names;
}

[[noreturn]] void cannot_write(const std::string& path, const std::string& why) {
    const std::filesystem::path file(path);
    const std::lock_guard lock(staging_names_mutex());
    const auto staged = staging_names().find(file.parent_path().string());
    if (staged != staging_names().end())
        throw InputError("cannot write " + file.filename().string() + " of " + staged->second + ": " + why);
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

// Names of the temporaries being written, under temporary_files_mutex().
std::set<std::string>& live_temporaries() {
    static std::set<std::string> names;
    return names;
}

std::string random_digits() {
    unsigned char bytes[kRandomDigits / 2];
    if (::getrandom(bytes, sizeof bytes, 0) != ssize_t(sizeof bytes)) {
        std::random_device device;
        for (unsigned char& byte : bytes) byte = static_cast<unsigned char>(device());
    }
    static const char kHex[] = "0123456789abcdef";
    std::string digits;
    for (unsigned char byte : bytes) {
        digits += kHex[byte >> 4];
        digits += kHex[byte & 15];
    }
    return digits;
}

// Tries fresh random names while `make` finds the name taken.
template <typename Make>
bool make_exclusively(const std::string& prefix, std::string& path, Make make) {
    for (int tries = 0; tries < 100; ++tries) {
        path = prefix + random_digits();
        if (make(path)) return true;
        if (errno != EEXIST) return false;
    }
    return false;
}

// Writes through a device or FIFO in place; false where the name turned out to be a regular file after all.
bool write_through(const std::string& path, std::span<const std::string_view> pieces) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC);   // no O_CREAT: it makes nothing
    if (fd < 0) cannot_write(path, std::strerror(errno));
    struct stat status {};
    if (::fstat(fd, &status) != 0 || S_ISREG(status.st_mode)) {
        ::close(fd);
        return false;
    }
    try {
        for (std::string_view piece : pieces) write_all(fd, piece, path);
    } catch (...) {
        ::close(fd);
        throw;
    }
    if (::close(fd) != 0) cannot_write(path, std::strerror(errno));
    return true;
}

void write_through_temporary(const std::string& path, std::span<const std::string_view> pieces, Durability durability) {
    const std::lock_guard temporaries(temporary_files_mutex());
    const OwnFile temporary = create_own_file(temporary_prefix(path, ".tmp"));
    if (temporary.fd < 0) cannot_write(path, std::strerror(errno));
    live_temporaries().insert(temporary.path);
    auto discard = [&] {
        remove_own_file(temporary);
        live_temporaries().erase(temporary.path);
    };
    try {
        for (std::string_view piece : pieces) write_all(temporary.fd, piece, path);
        if (durability == Durability::synced && ::fsync(temporary.fd) != 0) cannot_write(path, std::strerror(errno));
    } catch (...) {
        ::close(temporary.fd);
        discard();
        throw;
    }
    if (::close(temporary.fd) != 0 || ::rename(temporary.path.c_str(), path.c_str()) != 0) {
        const std::string why = std::strerror(errno);
        discard();
        cannot_write(path, why);
    }
    live_temporaries().erase(temporary.path);
}

}  // namespace

void name_staging_folder(const std::string& folder, const std::string& named) {
    const std::lock_guard lock(staging_names_mutex());
    if (named.empty()) staging_names().erase(folder);
    else staging_names()[folder] = named;
}

std::string file_type_name(mode_t mode) {
    if (S_ISREG(mode)) return "a regular file";
    if (S_ISDIR(mode)) return "a folder";
    if (S_ISCHR(mode)) return "a character device";
    if (S_ISBLK(mode)) return "a block device";
    if (S_ISFIFO(mode)) return "a FIFO";
    if (S_ISSOCK(mode)) return "a socket";
    return "not a regular file";
}

bool is_written_through(const std::string& path) {
    struct stat status {};
    return ::stat(path.c_str(), &status) == 0 && (S_ISCHR(status.st_mode) || S_ISFIFO(status.st_mode));
}

std::optional<std::string> refused_output(const std::string& path) {
    struct stat status {};
    if (::stat(path.c_str(), &status) != 0) return std::nullopt;
    if (S_ISREG(status.st_mode) || S_ISCHR(status.st_mode) || S_ISFIFO(status.st_mode)) return std::nullopt;
    return "it is " + file_type_name(status.st_mode) +
           "; popengine writes regular files, and through character devices (/dev/null) and FIFOs";
}

void write_file_atomically(const std::string& path, std::span<const std::string_view> pieces, Durability durability) {
    if (const auto refused = refused_output(path)) cannot_write(path, *refused);
    if (is_written_through(path) && write_through(path, pieces)) return;
    write_through_temporary(path, pieces, durability);
    if (durability == Durability::synced) sync_folder_of(path);
}

std::string temporary_prefix(const std::string& output, std::string_view suffix) {
    return output + std::string(suffix) + std::to_string(::getpid()) + "-";
}

std::optional<pid_t> temporary_owner(std::string_view name, std::string_view output, std::string_view suffix) {
    if (name.size() <= output.size() + suffix.size() || name.substr(0, output.size()) != output ||
        name.substr(output.size(), suffix.size()) != suffix)
        return std::nullopt;
    const std::string_view rest = name.substr(output.size() + suffix.size());
    const std::size_t dash = rest.find('-');
    if (dash == 0 || dash > 9 || rest.size() != dash + 1 + kRandomDigits) return std::nullopt;
    const std::string_view digits = rest.substr(0, dash), random = rest.substr(dash + 1);
    if (digits.find_first_not_of("0123456789") != std::string_view::npos ||
        random.find_first_not_of("0123456789abcdef") != std::string_view::npos)
        return std::nullopt;
    return pid_t(std::stol(std::string(digits)));
}

OwnFile create_own_file(const std::string& prefix) {
    OwnFile file;
    make_exclusively(prefix, file.path, [&](const std::string& path) {
        file.fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
        return file.fd >= 0;
    });
    struct stat status {};
    if (file.fd >= 0 && ::fstat(file.fd, &status) == 0) {
        file.device = status.st_dev;
        file.inode = status.st_ino;
    }
    return file;
}

void remove_own_file(const OwnFile& file) {
    struct stat status {};
    if (::lstat(file.path.c_str(), &status) == 0 && status.st_dev == file.device && status.st_ino == file.inode)
        ::unlink(file.path.c_str());
}

std::string create_own_folder(const std::string& prefix) {
    std::string path;
    if (!make_exclusively(prefix, path, [](const std::string& name) { return ::mkdir(name.c_str(), 0777) == 0; }))
        return {};
    return path;
}

void remove_live_temporaries() {
    for (const std::string& path : live_temporaries()) ::unlink(path.c_str());
}

}  // namespace pe
