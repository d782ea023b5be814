// The hostile cases of issue 27, replayed as a user (or another user sharing the folder) would: a symlink planted
// at a temporary's name mid-run, outputs that are device nodes or FIFOs, a user folder named like a staging
// folder, checkpoints that are sparse, FIFOs or devices. Each leaves the user's file, node and folder as it was.
// scripts/hostile.sh replays the same cases by hand.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using pe::test::read_file;
using pe::test::write_file;

const std::string kCli = POPENGINE_CLI;

struct ShellRun {
    int exit_code = -1;
    std::string output;
    long peak_kilobytes = 0;   // the process's largest resident set
    double seconds = 0;
};

// `script` run by sh in `folder`; `$POPENGINE` is the CLI. A script that ends in `exec $POPENGINE ...` makes
// the shell's own id ($$) popengine's, so it can plant files at the names that process would use.
ShellRun run_in(const fs::path& folder, const std::string& script) {
    const fs::path log = folder.parent_path() / (folder.filename().string() + ".log");
    const std::string command = "cd '" + folder.string() + "' || exit 1; POPENGINE='" + kCli + "'; " + script;
    const auto started = std::chrono::steady_clock::now();
    const pid_t pid = ::fork();
    if (pid == 0) {
        const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        ::dup2(fd, 1);
        ::dup2(fd, 2);
        ::execl("/bin/sh", "sh", "-c", command.c_str(), nullptr);
        ::_exit(127);
    }
    int status = 0;
    struct rusage usage {};
    ::wait4(pid, &status, 0, &usage);
    ShellRun run;
    run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    run.peak_kilobytes = usage.ru_maxrss;
    run.output = read_file(log);
    fs::remove(log);
    return run;
}

bool is_character_device(const fs::path& path, dev_t device) {
    struct stat status {};
    return ::lstat(path.c_str(), &status) == 0 && S_ISCHR(status.st_mode) && status.st_rdev == device;
}

// A character device node like /dev/null (1, 3), made in the test's folder; false where this user cannot.
bool make_null_device(const fs::path& path) { return ::mknod(path.c_str(), S_IFCHR | 0666, makedev(1, 3)) == 0; }

std::map<std::string, std::string> files_in(const fs::path& folder) {
    std::map<std::string, std::string> files;
    for (const auto& entry : fs::recursive_directory_iterator(folder))
        files[fs::relative(entry.path(), folder).string()] =
            entry.is_symlink() ? "-> " + fs::read_symlink(entry.path()).string()
                               : entry.is_regular_file() ? read_file(entry.path()) : "<not a file>";
    return files;
}

const std::string kGaRun = "$POPENGINE ga --backend cpu --population 16 --ac 0";
const std::string kQuickLearn = "$POPENGINE learn --backend cpu --mi 3 --population 16 --runs 4 --ql-iterations 2 --ql-steps 3";

// Issue 27, 1: a symlink planted at FILE.tmpPID after the start-up check, while the run writes, once made
// popengine write its result into the link's target (any file the planter chose) and replace FILE with the link.
TEST(HostileOutputs, ASymlinkPlantedAtATemporaryNameIsNeverWrittenThrough) {
    pe::test::TemporaryFolder folder("hostile_symlink_race");
    write_file(folder.path() / "precious.txt", "the user's file");
    const std::string plant = "(sleep 0.3; for name in race.json ck.bin; do ln -s \"$PWD/precious.txt\" $name.tmp$p; done) & ";
    const ShellRun run = run_in(folder.path(), "p=$$; " + plant + "exec " + kGaRun +
                                              " --mi 400 --checkpoint ck.bin --checkpoint-every 1 --out race.json");
    ASSERT_EQ(run.exit_code, 0) << run.output;
    EXPECT_EQ(read_file(folder.path() / "precious.txt"), "the user's file");
    for (const char* output : {"race.json", "ck.bin"}) {
        EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(folder.path() / output))) << output;
    }
    EXPECT_NO_THROW(nlohmann::json::parse(read_file(folder.path() / "race.json")));
}

// Issue 27, 5: the start-up check once removed a user's file named FILE.tmpPID and created a file where a
// dangling symlink of that name pointed.
TEST(HostileOutputs, TheStartUpCheckTouchesNothingAtATemporaryName) {
    pe::test::TemporaryFolder folder("hostile_probe");
    const ShellRun run = run_in(folder.path(), "echo mine > g.json.tmp$$; ln -s \"$PWD/made_by_popengine\" ck.bin.tmp$$; exec " +
                                              kGaRun + " --mi 2 --checkpoint ck.bin --out g.json");
    ASSERT_EQ(run.exit_code, 0) << run.output;
    EXPECT_FALSE(fs::exists(fs::symlink_status(folder.path() / "made_by_popengine")));
    int kept = 0;
    for (const auto& [name, bytes] : files_in(folder.path())) {
        if (name.find("g.json.tmp") == 0) kept += bytes == "mine\n";
        if (name.find("ck.bin.tmp") == 0) kept += bytes.rfind("-> ", 0) == 0;
    }
    EXPECT_EQ(kept, 2) << "the user's file and link are both still there";
}

// Issue 27, 2: `--out` or `--checkpoint` on a device node or FIFO once replaced it with a regular file.
TEST(HostileOutputs, DeviceNodesAreWrittenThroughAndKept) {
    pe::test::TemporaryFolder folder("hostile_devices");
    if (!make_null_device(folder.path() / "null") || !make_null_device(folder.path() / "ck_null"))
        GTEST_SKIP() << "mknod needs CAP_MKNOD (the tests run as root in CI)";
    const dev_t null = makedev(1, 3);
    const ShellRun ga = run_in(folder.path(), "exec " + kGaRun + " --mi 2 --checkpoint ck_null --out null");
    EXPECT_EQ(ga.exit_code, 0) << ga.output;
    const ShellRun learn = run_in(folder.path(), kQuickLearn + " --out null");
    EXPECT_EQ(learn.exit_code, 0) << learn.output;
    const ShellRun ql = run_in(folder.path(), "$POPENGINE ql --backend cpu --iterations 2 --checkpoint ck_null --out null");
    EXPECT_EQ(ql.exit_code, 0) << ql.output;
    EXPECT_TRUE(is_character_device(folder.path() / "null", null));
    EXPECT_TRUE(is_character_device(folder.path() / "ck_null", null));
    EXPECT_EQ(files_in(folder.path()).size(), 2u) << "no temporary and no results folder beside them";
}

TEST(HostileOutputs, ABlockDeviceOrSocketIsRefusedAndKept) {
    pe::test::TemporaryFolder folder("hostile_block");
    if (::mknod((folder.path() / "disk").c_str(), S_IFBLK | 0600, makedev(7, 200)) != 0)
        GTEST_SKIP() << "mknod needs CAP_MKNOD (the tests run as root in CI)";
    const ShellRun run = run_in(folder.path(), "exec " + kGaRun + " --mi 2 --out disk");
    EXPECT_EQ(run.exit_code, 2) << run.output;
    EXPECT_NE(run.output.find("--out disk: it is a block device"), std::string::npos) << run.output;
    struct stat status {};
    ASSERT_EQ(::lstat((folder.path() / "disk").c_str(), &status), 0);
    EXPECT_TRUE(S_ISBLK(status.st_mode));
}

TEST(HostileOutputs, AFifoIsWrittenThroughToItsReader) {
    pe::test::TemporaryFolder folder("hostile_fifo");
    ASSERT_EQ(::mkfifo((folder.path() / "pipe").c_str(), 0644), 0);
    const ShellRun run = run_in(folder.path(), "timeout 60 cat pipe > ../hostile_fifo_read.json & " + kGaRun +
                                                   " --mi 2 --out pipe; e=$?; wait; exit $e");
    const fs::path read = folder.path().parent_path() / "hostile_fifo_read.json";
    const std::string json = read_file(read);
    fs::remove(read);
    EXPECT_EQ(run.exit_code, 0) << run.output;
    EXPECT_NO_THROW(nlohmann::json::parse(json)) << json;
    EXPECT_TRUE(fs::is_fifo(fs::symlink_status(folder.path() / "pipe")));
    EXPECT_EQ(files_in(folder.path()).size(), 1u);
}

// Issue 27, 3: a user folder named OUT.partial-<this run's id> was removed whole.
TEST(HostileOutputs, AUserFolderNamedLikeAStagingFolderIsKept) {
    pe::test::TemporaryFolder folder("hostile_partial");
    const ShellRun run = run_in(folder.path(), "mkdir -p results.partial-$$/sub results.previous-$$ && echo thesis > "
                                          "results.partial-$$/sub/thesis.txt && exec " + kQuickLearn + " --out results");
    ASSERT_EQ(run.exit_code, 0) << run.output;
    int user_folders = 0;
    for (const auto& [name, bytes] : files_in(folder.path())) {
        if (name.find("results.partial-") == 0 && name.find("/sub/thesis.txt") != std::string::npos) {
            EXPECT_EQ(bytes, "thesis\n");
            ++user_folders;
        }
        if (name.find("results.previous-") == 0) ++user_folders;
    }
    EXPECT_EQ(user_folders, 2) << run.output;
    EXPECT_TRUE(fs::exists(folder.path() / "results" / "summary.json"));
}

// Issue 27, 5: a marker copied by hand into a folder of the user's once made popengine replace that folder whole.
TEST(HostileOutputs, AHandCopiedMarkerDoesNotMakeAFolderPopenginesToReplace) {
    pe::test::TemporaryFolder folder("hostile_marker");
    ASSERT_EQ(run_in(folder.path(), kQuickLearn + " --out results").exit_code, 0);
    fs::create_directories(folder.path() / "mine");
    fs::copy_file(folder.path() / "results" / ".popengine-results", folder.path() / "mine" / ".popengine-results");
    write_file(folder.path() / "mine" / "thesis.txt", "months of work");
    const auto before = files_in(folder.path() / "mine");
    const ShellRun run = run_in(folder.path(), kQuickLearn + " --out mine");
    EXPECT_EQ(run.exit_code, 2) << run.output;
    EXPECT_NE(run.output.find("popengine did not write"), std::string::npos) << run.output;
    EXPECT_EQ(files_in(folder.path() / "mine"), before);
}

// Issue 27, 5: four learns finishing together on one --out failed with misleading reasons; they now swap in
// one after the other, and the last to finish holds the folder.
TEST(HostileOutputs, ConcurrentLearnsOnOneFolderAllSucceed) {
    pe::test::TemporaryFolder folder("hostile_concurrent");
    std::string script;
    for (int i = 0; i < 4; ++i) script += "(" + kQuickLearn + " --seed " + std::to_string(i + 1) + " --out results; echo exit $?) & ";
    const ShellRun run = run_in(folder.path(), script + "wait");
    std::size_t successes = 0;
    for (std::size_t at = run.output.find("exit 0"); at != std::string::npos; at = run.output.find("exit 0", at + 1)) ++successes;
    EXPECT_EQ(successes, 4u) << run.output;
    EXPECT_TRUE(fs::exists(folder.path() / "results" / "summary.json"));
    EXPECT_EQ(files_in(folder.path()).count("results/.popengine-results"), 1u);
    for (const auto& entry : fs::directory_iterator(folder.path()))
        EXPECT_EQ(entry.path().filename(), "results") << "no staging or earlier folder is left";
}

// Issue 27, 5: with no inode (or byte) left for the marker, the message said "...: Success" and left an
// empty OUT.partial-PID. A file size limit of 0 stands in for the full file system.
TEST(HostileOutputs, AStagingFolderThatCannotBeMarkedIsRemovedAndTheReasonGiven) {
    pe::test::TemporaryFolder folder("hostile_no_space");
    // The limit only in a subshell: its output goes through a pipe to the log, which takes it.
    const ShellRun run = run_in(folder.path(), "(trap '' XFSZ; ulimit -f 0; " + kQuickLearn + " --out results 2>&1; echo exit $?) | cat");
    EXPECT_NE(run.output.find("exit 2"), std::string::npos) << run.output;
    EXPECT_NE(run.output.find("File too large"), std::string::npos) << run.output;
    EXPECT_EQ(run.output.find("Success"), std::string::npos) << run.output;
    EXPECT_TRUE(fs::is_empty(folder.path())) << "no staging folder is left";
}

// Issue 27, 4: --resume read the whole file before its magic (24 s and 3.9 GB for a 2 GB sparse file), and
// called a FIFO or /dev/zero "no such file".
TEST(HostileOutputs, ASparseCheckpointIsRefusedAtOnceInLittleMemory) {
    pe::test::TemporaryFolder folder("hostile_sparse");
    for (const std::string command : {"ga", "ql"}) {
        const ShellRun run = run_in(folder.path(), "truncate -s 2G sparse.ckpt && exec $POPENGINE " + command +
                                                  " --backend cpu --resume sparse.ckpt --checkpoint sparse.ckpt");
        EXPECT_EQ(run.exit_code, 2) << run.output;
        EXPECT_NE(run.output.find("sparse.ckpt is not a popengine"), std::string::npos) << run.output;
        EXPECT_LT(run.seconds, 5.0) << "truncate and a refusal: well under a second on an idle machine";
        EXPECT_LT(run.peak_kilobytes, 100 * 1024) << command;
        EXPECT_EQ(fs::file_size(folder.path() / "sparse.ckpt"), std::uintmax_t(2) << 30) << "the file is kept";
    }
}

TEST(HostileOutputs, AFifoOrDeviceGivenToResumeIsNamedAsSuch) {
    pe::test::TemporaryFolder folder("hostile_resume_fifo");
    ASSERT_EQ(::mkfifo((folder.path() / "pipe").c_str(), 0644), 0);
    for (const std::string command : {"ga", "ql"}) {
        const ShellRun fifo = run_in(folder.path(), "exec $POPENGINE " + command + " --backend cpu --resume pipe");
        EXPECT_EQ(fifo.exit_code, 2) << fifo.output;
        EXPECT_NE(fifo.output.find("--resume pipe: it is a FIFO, not a checkpoint file"), std::string::npos) << fifo.output;
        const ShellRun zero = run_in(folder.path(), "exec $POPENGINE " + command + " --backend cpu --resume /dev/zero");
        EXPECT_EQ(zero.exit_code, 2) << zero.output;
        EXPECT_NE(zero.output.find("it is a character device, not a checkpoint file"), std::string::npos) << zero.output;
        EXPECT_LT(zero.seconds, 5.0);
    }
    EXPECT_TRUE(fs::is_fifo(folder.path() / "pipe"));
}

}  // namespace
