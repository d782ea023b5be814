// Where the commands write, and the promise that goes with it: nothing popengine did not make is replaced or
// removed. Before any work each command
//   - compares every output with every input and with the other outputs, after resolving symlinks
//     (check_paths), so a typo cannot turn an input into a result;
//   - checks each output file's folder takes a new file (check_output_file) and each results folder is one
//     popengine made or an empty one (check_results_folder; it carries kResultsMarker);
//   - removes temporaries of its outputs left by processes that no longer exist (sweep_stale_temporaries).
// A run's temporaries are named after their output, its process id and random digits (temporary_prefix):
// FILE.tmpPID-R, FOLDER.partial-PID-R and FOLDER.previous-PID-R, each created exclusively, so nothing planted
// at such a name is written through or removed. An output that is a character device or FIFO (/dev/null) is
// written through in place; a results folder given as a character device takes every file through it.
// SIGINT and SIGTERM remove the running process's temporaries (SignalCleanup), keeping finished outputs and
// checkpoints, which are only ever renamed into place whole.
#pragma once
#include <filesystem>
#include <mutex>
#include <set>
#include <string>
#include <vector>

namespace pe::cli::outputs {

namespace fs = std::filesystem;

// The file popengine writes into every results folder, listing the files it wrote there: only a folder holding
// nothing else (or an empty one) is replaced.
inline constexpr const char* kResultsMarker = ".popengine-results";

// A path as the user gave it, with the flag that gave it, for messages.
struct NamedPath {
    std::string flag;   // e.g. "--bvh"
    std::string path;
};
struct OutputPath {
    NamedPath named;
    bool folder = false;   // a results folder, replaced whole: nothing may live inside it
};

// Absolute, with symlinks, "." and ".." resolved as far as the path exists; no trailing separator.
fs::path resolved(const std::string& path);

// Refuses an output that is an input or another output, a results folder that holds an input or the working
// directory, and an output file inside a results folder.
void check_paths(const std::string& command, const std::vector<NamedPath>& inputs, const std::vector<OutputPath>& outputs);

// An output file is no folder, block device or socket, and its folder takes a new file: checked by creating
// and removing a temporary of its own, which is what the write will do. A device or FIFO needs only be writable.
void check_output_file(const std::string& command, const NamedPath& out);

// A results folder may be replaced only when it is empty or holds only what popengine listed in its marker.
void check_results_folder(const std::string& command, const NamedPath& out);

// Temporaries of `output` whose process has died (killed, or the machine stopped) are removed; a
// FOLDER.previous-PID-R whose swap never finished is put back when FOLDER is missing. Folders are touched only
// when they carry the marker.
void sweep_stale_temporaries(const std::string& output);

// What a signal removes: the temporaries being written, and whole staging folders.
class SignalCleanup {
public:
    static SignalCleanup& instance();
    // `resume_argument`: what --resume takes to continue from it (under --mpi the name without .rankR).
    void add_checkpoint(const std::string& path, const std::string& resume_argument);
    void add_staging_folder(const std::string& path);
    void remove_staging_folder(const std::string& path);
    // Held while a results folder is swapped in: a signal waits for the swap to finish rather than split it.
    std::unique_lock<std::mutex> hold() { return std::unique_lock(mutex_); }

    // Blocks SIGINT and SIGTERM in this thread and every thread started after it (call it first thing in
    // main), and waits for them on a thread of its own, where removing files is safe, unlike in a handler.
    void install();

private:
    [[noreturn]] void clean_up_and_die(int signal);

    std::mutex mutex_;
    std::set<std::string> folders_;
    std::string checkpoint_;
    std::string resume_argument_;
};

// A results folder written beside its target (FOLDER.partial-PID-R, made exclusively, with the marker) and
// swapped in whole, so the target is never half-written and is replaced only when check_results_folder allows
// it. Given a character device (/dev/null), every file is written through it and nothing is swapped.
class ResultsFolder {
public:
    ResultsFolder(std::string command, const NamedPath& out);
    ~ResultsFolder();
    ResultsFolder(const ResultsFolder&) = delete;
    ResultsFolder& operator=(const ResultsFolder&) = delete;

    // Where to write `name`; a write that fails there names it as `name` of the target (name_staging_folder).
    std::string file(const std::string& name) const;
    // Whether the target is a device every file is written through (nothing is kept).
    bool discards() const { return staging_.empty(); }
    // The earlier folder is moved aside, the new one renamed into place, the earlier one removed; on a failure
    // the earlier folder is put back and the new results are discarded. Concurrent runs on one target commit
    // one after the other: the last to finish holds it.
    void commit();

private:
    void swap_in();

    std::string command_;
    std::string named_;
    fs::path target_;
    fs::path staging_;   // empty where the target is a device written through
    bool committed_ = false;
};

}  // namespace pe::cli::outputs
