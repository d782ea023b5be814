#include "output_paths.hpp"

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <optional>
#include <thread>

#include "../errors.hpp"
#include "../temporary_files.hpp"

namespace pe::cli::outputs {
namespace {

[[noreturn]] void refuse(const std::string& command, const std::string& what) {
    throw InputError("popengine " + command + ": " + what + "; nothing was written");
}

// Whether `inner` is `outer` or lies somewhere below it.
bool is_within(const fs::path& inner, const fs::path& outer) {
    const auto [mismatch, _] = std::mismatch(outer.begin(), outer.end(), inner.begin(), inner.end());
    return mismatch == outer.end();
}

bool is_character_device(const fs::path& path) {
    struct stat status {};
    return ::stat(path.c_str(), &status) == 0 && S_ISCHR(status.st_mode);
}

const std::string kMarkerHeading = "popengine results: popengine replaces this folder whole while it holds only these files";

// The names a results folder's marker lists, or nothing where `folder` carries no marker of popengine's.
std::optional<std::set<std::string>> listed_results(const fs::path& folder) {
    std::error_code error;
    if (!fs::is_regular_file(fs::symlink_status(folder / kResultsMarker, error))) return std::nullopt;
    std::ifstream marker(folder / kResultsMarker);
    std::string line;
    if (!std::getline(marker, line) || line != kMarkerHeading) return std::nullopt;
    std::set<std::string> names;
    while (std::getline(marker, line)) names.insert(line);
    return names;
}

// Empty, or the marker and the regular files it lists: a marker copied by hand into a folder lists none of the
// folder's own files, so that folder is kept.
bool holds_only_results(const fs::path& folder) {
    std::error_code error;
    if (fs::is_empty(folder, error)) return true;
    const auto listed = listed_results(folder);
    if (!listed) return false;
    for (fs::directory_iterator entry(folder, error), end; !error && entry != end; entry.increment(error)) {
        const std::string name = entry->path().filename().string();
        std::error_code ignored;
        if (name == kResultsMarker) continue;
        if (!listed->count(name) || !fs::is_regular_file(fs::symlink_status(entry->path(), ignored))) return false;
    }
    return !error;
}

// A staging folder of a run that died: the marker, and regular files only (the listed ones and their
// temporaries; its marker lists nothing until the commit).
bool is_abandoned_staging(const fs::path& folder) {
    std::error_code error;
    if (!listed_results(folder)) return false;
    for (fs::directory_iterator entry(folder, error), end; !error && entry != end; entry.increment(error)) {
        std::error_code ignored;
        if (!fs::is_regular_file(fs::symlink_status(entry->path(), ignored))) return false;
    }
    return !error;
}

// A new file of `text` in a folder of this process's own; false, with errno set, where it could not be written
// whole (no inode or byte left on the device).
bool write_new_file(const fs::path& path, const std::string& text) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
    if (fd < 0) return false;
    const ssize_t written = ::write(fd, text.data(), text.size());
    const int write_errno = written < 0 ? errno : ENOSPC;
    const bool whole = written == ssize_t(text.size());
    if (::close(fd) != 0 || !whole) {
        if (!whole) errno = write_errno;
        return false;
    }
    return true;
}

bool process_is_gone(pid_t pid) { return pid != ::getpid() && ::kill(pid, 0) != 0 && errno == ESRCH; }

// rename(2) that never replaces what is at `to` (an empty folder someone made there meanwhile, say).
bool rename_without_replacing(const fs::path& from, const fs::path& to) {
    if (::renameat2(AT_FDCWD, from.c_str(), AT_FDCWD, to.c_str(), RENAME_NOREPLACE) == 0) return true;
    if (errno != EINVAL && errno != ENOSYS) return false;   // a file system without the flag
    std::error_code error;
    if (fs::exists(fs::symlink_status(to, error))) {
        errno = EEXIST;
        return false;
    }
    return ::rename(from.c_str(), to.c_str()) == 0;
}

// Held by a commit: runs that finish together on one target swap one after the other (flock on its folder).
class FolderLock {
public:
    explicit FolderLock(const fs::path& folder) : fd_(::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC)) {
        if (fd_ >= 0) ::flock(fd_, LOCK_EX);
    }
    ~FolderLock() {
        if (fd_ >= 0) ::close(fd_);
    }
    FolderLock(const FolderLock&) = delete;
    FolderLock& operator=(const FolderLock&) = delete;

private:
    int fd_;
};

}  // namespace

fs::path resolved(const std::string& path) {
    std::error_code error;
    fs::path full = fs::weakly_canonical(fs::absolute(path), error);
    if (error) full = fs::absolute(path).lexically_normal();
    if (!full.has_filename() && full.has_parent_path() && full != full.root_path()) full = full.parent_path();
    return full;
}

void check_paths(const std::string& command, const std::vector<NamedPath>& inputs, const std::vector<OutputPath>& outputs) {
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

void check_output_file(const std::string& command, const NamedPath& out) {
    const fs::path target = resolved(out.path);
    const std::string named = out.flag + " " + out.path;
    std::error_code error;
    if (fs::is_directory(target, error)) refuse(command, named + " is a folder; give a file name");
    if (const auto refused = refused_output(out.path)) refuse(command, named + ": " + *refused);
    if (is_written_through(out.path)) {
        if (::access(out.path.c_str(), W_OK) != 0) refuse(command, named + ": " + std::strerror(errno));
        return;
    }
    const fs::path folder = fs::absolute(out.path).parent_path();
    if (!fs::is_directory(folder, error)) refuse(command, named + ": the folder " + folder.string() + " does not exist");
    // The write's own kind of temporary, made exclusively: nothing at any other name is created or removed.
    const OwnFile probe = create_own_file(temporary_prefix(out.path, ".tmp"));
    if (probe.fd < 0) refuse(command, named + ": cannot create a file in " + folder.string() + ": " + std::strerror(errno));
    ::close(probe.fd);
    remove_own_file(probe);
}

void check_results_folder(const std::string& command, const NamedPath& out) {
    const fs::path target = resolved(out.path);
    const std::string named = out.flag + " " + out.path;
    std::error_code error;
    const fs::file_status status = fs::symlink_status(target, error);
    if (!fs::exists(status) || is_character_device(target)) return;
    if (!fs::is_directory(status))
        refuse(command, named + " exists and is not a folder (nor a character device such as /dev/null); give a new "
                                "or an empty folder");
    if (!holds_only_results(target))
        refuse(command, named + " holds files popengine did not write (its " + std::string(kResultsMarker) +
                            " does not list them all); give a new or an empty folder, or an earlier popengine results folder");
}

void sweep_stale_temporaries(const std::string& output) {
    const fs::path target = resolved(output);
    const std::string name = target.filename().string();
    std::error_code error;
    for (fs::directory_iterator entry(target.parent_path(), error), end; !error && entry != end; entry.increment(error)) {
        const std::string entry_name = entry->path().filename().string();
        std::error_code ignored;
        if (auto pid = temporary_owner(entry_name, name, ".tmp"); pid && process_is_gone(*pid)) {
            if (fs::is_regular_file(fs::symlink_status(entry->path(), ignored))) fs::remove(entry->path(), ignored);
        } else if (auto pid = temporary_owner(entry_name, name, ".partial-"); pid && process_is_gone(*pid)) {
            if (is_abandoned_staging(entry->path())) fs::remove_all(entry->path(), ignored);
        } else if (auto pid = temporary_owner(entry_name, name, ".previous-"); pid && process_is_gone(*pid)) {
            if (!listed_results(entry->path()) || !holds_only_results(entry->path())) continue;
            if (!fs::exists(fs::symlink_status(target, ignored))) rename_without_replacing(entry->path(), target);
            else fs::remove_all(entry->path(), ignored);
        }
    }
}

SignalCleanup& SignalCleanup::instance() {
    static SignalCleanup cleanup;
    return cleanup;
}

void SignalCleanup::add_checkpoint(const std::string& path, const std::string& resume_argument) {
    std::lock_guard lock(mutex_);
    checkpoint_ = path;
    resume_argument_ = resume_argument;
}

void SignalCleanup::add_staging_folder(const std::string& path) {
    std::lock_guard lock(mutex_);
    folders_.insert(path);
}

void SignalCleanup::remove_staging_folder(const std::string& path) {
    std::lock_guard lock(mutex_);
    folders_.erase(path);
}

void SignalCleanup::install() {
    sigset_t signals;
    sigemptyset(&signals);
    sigaddset(&signals, SIGINT);
    sigaddset(&signals, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &signals, nullptr);
    std::thread([signals] {
        int signal = 0;
        if (sigwait(&signals, &signal) == 0) instance().clean_up_and_die(signal);
    }).detach();
}

void SignalCleanup::clean_up_and_die(int signal) {
    std::lock_guard lock(mutex_);   // held to the end: no output is renamed into place after this point
    std::lock_guard temporaries(temporary_files_mutex());   // nor a temporary made or left half-written
    remove_live_temporaries();
    std::error_code ignored;
    for (const std::string& path : folders_) fs::remove_all(path, ignored);   // made by this process (create_own_folder)
    std::cerr << "\npopengine: stopped by " << (signal == SIGINT ? "SIGINT" : "SIGTERM")
              << "; the run's temporary files are removed";
    if (!checkpoint_.empty() && fs::exists(checkpoint_, ignored))
        std::cerr << "; " << checkpoint_ << " holds the last checkpoint (--resume " << resume_argument_ << ")";
    std::cerr << std::endl;
    // Die of the signal itself, so the parent sees what stopped the run (exit status 128 + signal).
    sigset_t signals;
    sigemptyset(&signals);
    sigaddset(&signals, signal);
    ::signal(signal, SIG_DFL);
    pthread_sigmask(SIG_UNBLOCK, &signals, nullptr);
    ::raise(signal);
    ::_exit(128 + signal);
}

ResultsFolder::ResultsFolder(std::string command, const NamedPath& out)
    : command_(std::move(command)), named_(out.flag + " " + out.path), target_(resolved(out.path)) {
    check_results_folder(command_, out);
    if (is_character_device(target_)) return;
    sweep_stale_temporaries(out.path);
    staging_ = create_own_folder(temporary_prefix(target_.string(), ".partial-"));
    if (staging_.empty())
        refuse(command_, "cannot create the results folder beside " + named_ + ": " + std::strerror(errno));
    if (!write_new_file(staging_ / kResultsMarker, kMarkerHeading + "\n")) {
        const std::string why = std::strerror(errno);
        std::error_code ignored;
        fs::remove_all(staging_, ignored);   // made by this process just now
        refuse(command_, "cannot create the results folder beside " + named_ + ": " + why);
    }
    SignalCleanup::instance().add_staging_folder(staging_.string());
    name_staging_folder(staging_.string(), named_);
}

ResultsFolder::~ResultsFolder() {
    if (staging_.empty()) return;
    name_staging_folder(staging_.string(), "");
    if (committed_) return;
    std::error_code ignored;
    fs::remove_all(staging_, ignored);
    SignalCleanup::instance().remove_staging_folder(staging_.string());
}

std::string ResultsFolder::file(const std::string& name) const {
    return staging_.empty() ? target_.string() : (staging_ / name).string();
}

void ResultsFolder::commit() {
    if (staging_.empty()) return;
    // The marker lists what the run wrote: only those files make the folder popengine's to replace later.
    std::set<std::string> names;
    std::error_code error;
    for (const auto& entry : fs::directory_iterator(staging_, error))
        if (entry.path().filename() != kResultsMarker) names.insert(entry.path().filename().string());
    std::string listing = kMarkerHeading + "\n";
    for (const std::string& name : names) listing += name + "\n";
    const std::string_view pieces[] = {listing};
    write_file_atomically((staging_ / kResultsMarker).string(), pieces, Durability::unsynced);
    const FolderLock lock(target_.parent_path());
    swap_in();
}

void ResultsFolder::swap_in() {
    auto signals_wait = SignalCleanup::instance().hold();
    std::error_code missing;   // symlink_status reports a missing target as an error too
    const bool existed = fs::exists(fs::symlink_status(target_, missing));
    if (existed && !holds_only_results(target_))
        throw InputError("popengine " + command_ + ": " + named_ + " was changed during the run and now holds files "
                         "popengine did not write; it is left as it is and the new results are discarded");
    fs::path aside;
    bool moved = true;
    if (existed) {
        // An exclusive name for the earlier folder: rename it there, never over anything.
        const std::string made = create_own_folder(temporary_prefix(target_.string(), ".previous-"));
        moved = !made.empty() && ::rmdir(made.c_str()) == 0 && rename_without_replacing(target_, made);
        aside = made;
    }
    moved = moved && rename_without_replacing(staging_, target_);
    if (!moved) {
        const std::string why = std::strerror(errno);
        if (existed && !aside.empty() && !fs::exists(fs::symlink_status(target_, missing)))
            rename_without_replacing(aside, target_);
        throw InputError("popengine " + command_ + ": could not move the results into " + named_ + ": " + why + "; " +
                         named_ + " is left as it was and the new results are discarded");
    }
    committed_ = true;
    signals_wait.unlock();
    SignalCleanup::instance().remove_staging_folder(staging_.string());
    // A signal from here on leaves FOLDER.previous-PID-R, marked, for the next run's sweep.
    std::error_code ignored;
    if (existed) fs::remove_all(aside, ignored);
}

}  // namespace pe::cli::outputs
