// Every file popengine writes (checkpoints, result files) goes through write_file_atomically. Its temporaries
// are created exclusively under names nobody can guess, so a link or file planted beside the output is never
// written through or removed; a device node or FIFO at the output is written through, never replaced.
//
// write_file_atomically holds temporary_files_mutex() from a temporary's creation to its rename. The CLI's
// signal thread (cli/output_paths.hpp) takes the lock before remove_live_temporaries and keeps it until the
// process dies, so no temporary is half-made while it looks and none is made after.
#pragma once
#include <sys/types.h>

#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace pe {

inline std::mutex& temporary_files_mutex() {
    static std::mutex mutex;
    return mutex;
}

enum class Durability {
    unsynced,   // a result file: a crash may lose it, never leave it half-written
    synced,     // a checkpoint: on disk, and its folder's entry too, before the call returns
};

// A folder's name for messages while it is staged under another: a write into RESULTS.partial-PID-R/x.csv that
// fails reads "cannot write x.csv of --out RESULTS: ...", not naming a folder its owner removes on the way out.
// An empty `named` forgets the folder.
void name_staging_folder(const std::string& folder, const std::string& named);

// Writes the pieces, in order, to `path`. A new or regular file is written to a temporary beside it and
// renamed over it whole; a character device or FIFO (/dev/null, to discard) is written through, never
// replaced; anything else (a block device, a socket, a folder) is refused. Throws InputError "cannot write
// PATH: WHY"; the temporary never outlives a failure.
void write_file_atomically(const std::string& path, std::span<const std::string_view> pieces, Durability durability);

// Whether write_file_atomically writes through `path` in place: it exists and is a character device or a FIFO.
bool is_written_through(const std::string& path);

// Why write_file_atomically refuses an existing `path` ("it is a block device"), or nothing where it takes it.
std::optional<std::string> refused_output(const std::string& path);

// A temporary's name: OUTPUT + suffix + this process's id + '-' + kRandomDigits random hex digits, so that a
// later run knows whose it is (temporary_owner) and nobody can plant anything at it in advance.
inline constexpr std::size_t kRandomDigits = 12;
std::string temporary_prefix(const std::string& output, std::string_view suffix);
// The process id in `name` where it is such a name of `output` (a file name, no folder) and `suffix`.
std::optional<pid_t> temporary_owner(std::string_view name, std::string_view output, std::string_view suffix);

// A file created exclusively (O_CREAT | O_EXCL | O_NOFOLLOW) at `prefix` + random digits; fd is -1, with errno
// set, where none could be.
struct OwnFile {
    int fd = -1;
    std::string path;
    dev_t device = 0;   // which file it is, for remove_own_file
    ino_t inode = 0;
};
OwnFile create_own_file(const std::string& prefix);
// Removes `file.path` only while that name is still the file create_own_file made.
void remove_own_file(const OwnFile& file);
// A folder made by mkdir (which never follows a link) at `prefix` + random digits; empty, with errno set,
// where none could be.
std::string create_own_folder(const std::string& prefix);

// Removes the temporaries being written now; the caller holds temporary_files_mutex().
void remove_live_temporaries();

// What a file of this mode is, for messages: "a FIFO", "a character device", "a folder".
std::string file_type_name(mode_t mode);

}  // namespace pe
