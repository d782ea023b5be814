// Every write through a temporary file (checkpoints, result files) holds this lock from the temporary's creation
// to its rename. The CLI's signal thread (cli/output_paths.hpp) takes it before removing temporaries and keeps
// it until the process dies, so no temporary is half-made while it looks and none is made after.
#pragma once
#include <mutex>

namespace pe {

inline std::mutex& temporary_files_mutex() {
    static std::mutex mutex;
    return mutex;
}

}  // namespace pe
