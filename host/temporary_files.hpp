// Every write through a temporary file (checkpoints, result files) goes through write_file_atomically, which holds
// temporary_files_mutex() from the temporary's creation to its rename. The CLI's signal thread
// (cli/output_paths.hpp) takes the lock before removing temporaries and keeps it until the process dies, so no
// temporary is half-made while it looks and none is made after.
#pragma once
#include <mutex>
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

// Writes the pieces, in order, to a temporary file beside `path` (named with the process id, so that two
// processes writing the same file never share one) and renames it over `path`. Throws InputError "cannot write
// PATH: WHY"; the temporary never outlives a failure.
void write_file_atomically(const std::string& path, std::span<const std::string_view> pieces, Durability durability);

}  // namespace pe
