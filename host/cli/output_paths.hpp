// Where the commands write, and the promise that goes with it: nothing popengine did not make is replaced or
// removed. Before any work each command
//   - compares every output with every input and with the other outputs, after resolving symlinks
//     (check_paths), so a typo cannot turn an input into a result;
//   - checks each output file's folder is writable (check_output_file) and each results folder is one popengine
//     made or an empty one (check_results_folder; it carries kResultsMarker);
//   - removes temporaries of its outputs left by processes that no longer exist (sweep_stale_temporaries).
// A run's temporaries are named after their output: FILE.tmpPID, FOLDER.partial-PID and FOLDER.previous-PID.
// SIGINT and SIGTERM remove those of the running process (install_signal_cleanup), keeping finished outputs
// and checkpoints, which are only ever renamed into place whole.
//
// Header-only: ga.cpp and ql.cpp, which use it, are also compiled alone into the flags fuzzer (fuzz/).
#pragma once
#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "errors.hpp"
#include "temporary_files.hpp"

namespace pe::cli::outputs {

namespace fs = std::filesystem;

// The file popengine writes into every results folder; only a folder holding it (or an empty one) is replaced.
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
inline fs::path resolved(const std::string& path) {
    std::error_code error;
    fs::path full = fs::weakly_canonical(fs::absolute(path), error);
    if (error) full = fs::absolute(path).lexically_normal();
    if (!full.has_filename() && full.has_parent_path() && full != full.root_path()) full = full.parent_path();
    return full;
}

// Whether `inner` is `outer` or lies somewhere below it.
inline bool is_within(const fs::path& inner, const fs::path& outer) {
    const auto [mismatch, _] = std::mismatch(outer.begin(), outer.end(), inner.begin(), inner.end());
    return mismatch == outer.end();
}

[[noreturn]] inline void refuse(const std::string& command, const std::string& what) {
    throw InputError("popengine " + command + ": " + what + "; nothing was written");
}

// Refuses an output that is an input or another output, a results folder that holds an input or the working
// directory, and an output file inside a results folder.
inline void check_paths(const std::string& command, const std::vector<NamedPath>& inputs,
                        const std::vector<OutputPath>& outputs) {
    const fs::path working = resolved(".");
    for (std::size_t o = 0; o < outputs.size(); ++o) {
        const NamedPath& out = outputs[o].named;
        const fs::path target = resolved(out.path);
        const std::string named = out.flag + " " + out.path;
        for (const NamedPath& in : inputs) {
            const fs::path source = resolved(in.path);
            if (source == target) refuse(command, named + " is the input " + in.flag + " " + in.path);
            if (outputs[o].folder && is_within(source, target))
                refuse(command, named + " would replace the folder holding the input " + in.flag + " " + in.path);
        }
        if (outputs[o].folder && is_within(working, target))
            refuse(command, named + " would replace the working directory or a folder holding it");
        for (std::size_t p = 0; p < outputs.size(); ++p) {
            if (p == o) continue;
            const fs::path other = resolved(outputs[p].named.path);
            const std::string other_named = outputs[p].named.flag + " " + outputs[p].named.path;
            if (other == target && p > o) refuse(command, named + " and " + other_named + " are the same file");
            if (outputs[o].folder && other != target && is_within(other, target))
                refuse(command, other_named + " lies inside the results folder " + named);
        }
    }
}

// An output file's folder exists and takes a new file, and the name is no folder: checked by creating and
// removing the file's own temporary name, which is what the write will do.
inline void check_output_file(const std::string& command, const NamedPath& out) {
    const fs::path target = resolved(out.path);
    const std::string named = out.flag + " " + out.path;
    std::error_code error;
    if (fs::is_directory(target, error)) refuse(command, named + " is a folder; give a file name");
    if (!fs::is_directory(target.parent_path(), error))
        refuse(command, named + ": the folder " + target.parent_path().string() + " does not exist");
    const std::string probe = target.string() + ".tmp" + std::to_string(::getpid());
    const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) refuse(command, named + ": cannot create a file in " + target.parent_path().string() + ": " + std::strerror(errno));
    ::close(fd);
    ::unlink(probe.c_str());
}

inline bool holds_only_results(const fs::path& folder) {
    std::error_code error;
    return fs::is_empty(folder, error) || fs::is_regular_file(folder / kResultsMarker, error);
}

// A results folder may be replaced only when popengine made it (it holds kResultsMarker) or it is empty.
inline void check_results_folder(const std::string& command, const NamedPath& out) {
    const fs::path target = resolved(out.path);
    const std::string named = out.flag + " " + out.path;
    std::error_code error;
    const fs::file_status status = fs::symlink_status(target, error);
    if (!fs::exists(status)) return;
    if (!fs::is_directory(status)) refuse(command, named + " exists and is not a folder; give a new or an empty folder");
    if (!holds_only_results(target))
        refuse(command, named + " holds files popengine did not write (it has no " + std::string(kResultsMarker) +
                            "); give a new or an empty folder, or an earlier popengine results folder");
}

// The id in a temporary's name, where `name` is `output` + one of the temporary suffixes + digits.
inline std::optional<pid_t> temporary_owner(const std::string& name, const std::string& output, const std::string& suffix) {
    const std::string prefix = output + suffix;
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) return std::nullopt;
    const std::string digits = name.substr(prefix.size());
    if (digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) return std::nullopt;
    return pid_t(std::stol(digits));
}

inline bool process_is_gone(pid_t pid) { return pid != ::getpid() && ::kill(pid, 0) != 0 && errno == ESRCH; }

// Temporaries of `output` whose process has died (killed, or the machine stopped) are removed; a
// FOLDER.previous-PID whose swap never finished is put back when FOLDER is missing. Folders are touched only
// when they carry the marker or are empty.
inline void sweep_stale_temporaries(const std::string& output) {
    const fs::path target = resolved(output);
    const std::string name = target.filename().string();
    std::error_code error;
    for (fs::directory_iterator entry(target.parent_path(), error), end; !error && entry != end; entry.increment(error)) {
        const std::string entry_name = entry->path().filename().string();
        std::error_code ignored;
        if (auto pid = temporary_owner(entry_name, name, ".tmp"); pid && process_is_gone(*pid)) {
            if (fs::is_regular_file(fs::symlink_status(entry->path(), ignored))) fs::remove(entry->path(), ignored);
        } else if (auto pid = temporary_owner(entry_name, name, ".partial-"); pid && process_is_gone(*pid)) {
            if (holds_only_results(entry->path())) fs::remove_all(entry->path(), ignored);
        } else if (auto pid = temporary_owner(entry_name, name, ".previous-"); pid && process_is_gone(*pid)) {
            if (!holds_only_results(entry->path())) continue;
            if (!fs::exists(fs::symlink_status(target, ignored))) fs::rename(entry->path(), target, ignored);
            else fs::remove_all(entry->path(), ignored);
        }
    }
}

// What a signal removes: the temporary names of the outputs being written, and whole staging folders.
class SignalCleanup {
public:
    static SignalCleanup& instance() {
        static SignalCleanup cleanup;
        return cleanup;
    }
    void add_output_file(const std::string& path) {
        std::lock_guard lock(mutex_);
        files_.insert(path);
    }
    // `resume_argument`: what --resume takes to continue from it (under --mpi the name without .rankR).
    void add_checkpoint(const std::string& path, const std::string& resume_argument) {
        std::lock_guard lock(mutex_);
        checkpoint_ = path;
        resume_argument_ = resume_argument;
    }
    void add_staging_folder(const std::string& path) {
        std::lock_guard lock(mutex_);
        folders_.insert(path);
    }
    void remove_staging_folder(const std::string& path) {
        std::lock_guard lock(mutex_);
        folders_.erase(path);
    }
    // Held while a results folder is swapped in: a signal waits for the swap to finish rather than split it.
    std::unique_lock<std::mutex> hold() { return std::unique_lock(mutex_); }

    // Blocks SIGINT and SIGTERM in this thread and every thread started after it (call it first thing in
    // main), and waits for them on a thread of its own, where removing files is safe, unlike in a handler.
    void install() {
        sigset_t signals;
        sigemptyset(&signals);
        sigaddset(&signals, SIGINT);
        sigaddset(&signals, SIGTERM);
        pthread_sigmask(SIG_BLOCK, &signals, nullptr);
        std::thread([signals] {
            int signal = 0;
            if (sigwait(&signals, &signal) == 0) instance().clean_up_and_die(signal, signals);
        }).detach();
    }

private:
    [[noreturn]] void clean_up_and_die(int signal, const sigset_t& signals) {
        std::lock_guard lock(mutex_);   // held to the end: no output is renamed into place after this point
        std::lock_guard temporaries(temporary_files_mutex());   // nor a temporary made or left half-written
        std::error_code ignored;
        for (const std::string& path : files_) fs::remove(path + ".tmp" + std::to_string(::getpid()), ignored);
        for (const std::string& path : folders_) fs::remove_all(path, ignored);
        std::cerr << "\npopengine: stopped by " << (signal == SIGINT ? "SIGINT" : "SIGTERM")
                  << "; the run's temporary files are removed";
        if (!checkpoint_.empty() && fs::exists(checkpoint_, ignored))
            std::cerr << "; " << checkpoint_ << " holds the last checkpoint (--resume " << resume_argument_ << ")";
        std::cerr << std::endl;
        // Die of the signal itself, so the parent sees what stopped the run (exit status 128 + signal).
        ::signal(signal, SIG_DFL);
        pthread_sigmask(SIG_UNBLOCK, &signals, nullptr);
        ::raise(signal);
        ::_exit(128 + signal);
    }

    std::mutex mutex_;
    std::set<std::string> files_;
    std::set<std::string> folders_;
    std::string checkpoint_;
    std::string resume_argument_;
};

// A results folder written beside its target (FOLDER.partial-PID, with the marker) and swapped in whole, so
// the target is never half-written and is replaced only when check_results_folder allows it.
class ResultsFolder {
public:
    ResultsFolder(std::string command, const NamedPath& out)
        : command_(std::move(command)), named_(out.flag + " " + out.path), target_(resolved(out.path)) {
        check_results_folder(command_, out);
        sweep_stale_temporaries(out.path);
        staging_ = target_;
        staging_ += ".partial-" + std::to_string(::getpid());
        std::error_code error;
        fs::remove_all(staging_, error);   // this process's name: a leftover of a dead process with our id
        fs::create_directories(staging_, error);
        if (!error) std::ofstream(staging_ / kResultsMarker) << "popengine results: popengine replaces this folder whole\n";
        if (error || !fs::exists(staging_ / kResultsMarker, error))
            refuse(command_, "cannot create the results folder beside " + named_ + ": " + error.message());
        SignalCleanup::instance().add_staging_folder(staging_.string());
    }
    ~ResultsFolder() {
        if (committed_) return;
        std::error_code ignored;
        fs::remove_all(staging_, ignored);
        SignalCleanup::instance().remove_staging_folder(staging_.string());
    }
    ResultsFolder(const ResultsFolder&) = delete;
    ResultsFolder& operator=(const ResultsFolder&) = delete;

    std::string file(const std::string& name) const { return (staging_ / name).string(); }

    // The earlier folder is moved aside, the new one renamed into place, the earlier one removed; on a failure
    // the earlier folder is put back and the new results are discarded.
    void commit() {
        auto signals_wait = SignalCleanup::instance().hold();
        fs::path previous = target_;
        previous += ".previous-" + std::to_string(::getpid());
        std::error_code missing;   // symlink_status reports a missing target as an error too
        const bool existed = fs::exists(fs::symlink_status(target_, missing));
        std::error_code error;
        if (existed && !holds_only_results(target_))
            throw InputError("popengine " + command_ + ": " + named_ + " was changed during the run and now holds files "
                             "popengine did not write; it is left as it is and the new results are discarded");
        if (existed) fs::rename(target_, previous, error);
        if (!error) fs::rename(staging_, target_, error);
        if (error) {
            std::error_code ignored;
            if (existed && !fs::exists(target_, ignored)) fs::rename(previous, target_, ignored);
            throw InputError("popengine " + command_ + ": could not move the results into " + named_ + ": " +
                             error.message() + "; " + named_ + " is left as it was and the new results are discarded");
        }
        committed_ = true;
        signals_wait.unlock();
        SignalCleanup::instance().remove_staging_folder(staging_.string());
        // A signal from here on leaves FOLDER.previous-PID, marked, for the next run's sweep.
        if (existed) fs::remove_all(previous, error);
    }

private:
    std::string command_;
    std::string named_;
    fs::path target_;
    fs::path staging_;
    bool committed_ = false;
};

}  // namespace pe::cli::outputs
