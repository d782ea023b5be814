// What the commands promise about their outputs (docs/reliability.md, Outputs): nothing popengine did not make is
// replaced or removed. Each case of issue 13 (F1-F4, the stale temporaries, SIGINT/SIGTERM) is run as a user would,
// and the user's files and folders are compared byte for byte afterwards.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <thread>

#include "test_support.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using pe::test::run_cli;

const std::string kQuickLearn = "learn --backend cpu --mi 3 --population 16 --runs 4 --ql-iterations 2 --ql-steps 3";
const std::string kQuickGa = "ga --backend cpu --mi 2 --population 8";
const std::string kWalk = std::string(POPENGINE_DATA_DIR) + "/cmu_07_01_walk.bvh";

std::string read_all(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

// Every file under `root` (or `root` itself when it is a file) with its bytes: equal snapshots, equal trees.
std::map<std::string, std::string> snapshot(const fs::path& root) {
    std::map<std::string, std::string> files;
    if (fs::is_regular_file(root)) return {{"", read_all(root)}};
    for (const auto& entry : fs::recursive_directory_iterator(root)) {
        const std::string name = fs::relative(entry.path(), root).string();
        files[name] = entry.is_regular_file() ? read_all(entry.path()) : "<folder>";
    }
    return files;
}

std::vector<std::string> names_in(const fs::path& folder) {
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(folder)) names.push_back(entry.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
}

void write(const fs::path& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

TEST(CliOutputs, LearnRefusesAFolderOfTheUsersFiles) {   // F1
    pe::test::TemporaryFolder folder("out_user_folder");
    const fs::path mine = folder.path() / "mine";
    fs::create_directories(mine / "sub");
    write(mine / "thesis.txt", "months of work");
    write(mine / "sub" / "data.csv", "1,2,3\n");
    const auto before = snapshot(folder.path());
    const auto run = run_cli(kQuickLearn + " --out " + mine.string());
    EXPECT_EQ(run.exit_code, 2) << run.output;
    EXPECT_NE(run.output.find("popengine did not write"), std::string::npos) << run.output;
    EXPECT_EQ(run.output.find("GA generation"), std::string::npos) << "refused before any work";
    EXPECT_EQ(snapshot(folder.path()), before);
}

TEST(CliOutputs, LearnRefusesTheFolderHoldingItsInput) {   // F1
    pe::test::TemporaryFolder folder("out_input_folder");
    fs::create_directories(folder.path() / "m" / "deeper");
    fs::copy_file(kWalk, folder.path() / "m" / "deeper" / "walk.bvh");
    const auto before = snapshot(folder.path());
    for (const fs::path& out : {folder.path() / "m" / "deeper", folder.path() / "m", folder.path()}) {
        const auto run = run_cli(kQuickLearn + " --bvh " + (folder.path() / "m" / "deeper" / "walk.bvh").string() +
                                 " --out " + out.string());
        EXPECT_EQ(run.exit_code, 2) << out << ": " << run.output;
        EXPECT_NE(run.output.find("holding the input --bvh"), std::string::npos) << run.output;
        EXPECT_EQ(snapshot(folder.path()), before) << out;
    }
}

TEST(CliOutputs, LearnRefusesTheWorkingDirectory) {   // F1: --out "$PWD"
    pe::test::TemporaryFolder folder("out_working_dir");
    write(folder.path() / "notes.txt", "mine");
    const auto before = snapshot(folder.path());
    const fs::path log = folder.path().parent_path() / ("out_working_dir_" + std::to_string(::getpid()) + ".log");
    const std::string command = "cd " + folder.path().string() + " && " + POPENGINE_CLI + " " + kQuickLearn +
                                " --out \"$PWD\" >" + log.string() + " 2>&1";
    const int status = std::system(command.c_str());
    const std::string output = read_all(log);
    fs::remove(log);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 2) << output;
    EXPECT_NE(output.find("working directory"), std::string::npos) << output;
    EXPECT_EQ(snapshot(folder.path()), before);
}

TEST(CliOutputs, LearnRefusesARegularFile) {   // F2
    pe::test::TemporaryFolder folder("out_regular_file");
    const fs::path file = folder.path() / "results";
    write(file, "a file the user keeps");
    const auto run = run_cli(kQuickLearn + " --out " + file.string());
    EXPECT_EQ(run.exit_code, 2) << run.output;
    EXPECT_NE(run.output.find("is not a folder"), std::string::npos) << run.output;
    EXPECT_EQ(read_all(file), "a file the user keeps");
    EXPECT_EQ(names_in(folder.path()), std::vector<std::string>{"results"});
}

TEST(CliOutputs, LearnReplacesAnEmptyFolderAndItsOwnEarlierResults) {
    pe::test::TemporaryFolder folder("out_own_results");
    const fs::path out = folder.path() / "results";
    fs::create_directories(out);
    ASSERT_EQ(run_cli(kQuickLearn + " --out " + out.string()).exit_code, 0);
    EXPECT_TRUE(fs::exists(out / ".popengine-results"));
    const auto again = run_cli(kQuickLearn + " --seed 2 --out " + out.string());
    EXPECT_EQ(again.exit_code, 0) << again.output;
    EXPECT_TRUE(fs::exists(out / "summary.json"));
    EXPECT_EQ(names_in(folder.path()), std::vector<std::string>{"results"}) << "no temporary is left beside it";
}

TEST(CliOutputs, GaRefusesToWriteOverItsInput) {   // F3
    pe::test::TemporaryFolder folder("out_ga_input");
    const fs::path walk = folder.path() / "w.bvh";
    fs::copy_file(kWalk, walk);
    fs::create_symlink(walk, folder.path() / "link.bvh");
    const auto before = snapshot(folder.path());
    const std::string bvh = " --bvh " + walk.string();
    for (const std::string& outputs : {bvh + " --out " + walk.string(),
                                       bvh + " --out " + (folder.path() / "g.json").string() + " --checkpoint " + walk.string(),
                                       bvh + " --out " + (folder.path() / "link.bvh").string(),
                                       " --bvh " + (folder.path() / "link.bvh").string() + " --out " +
                                           (folder.path() / "." / "w.bvh").string()}) {
        const auto run = run_cli(kQuickGa + outputs);
        EXPECT_EQ(run.exit_code, 2) << outputs << ": " << run.output;
        EXPECT_NE(run.output.find("is the input --bvh"), std::string::npos) << run.output;
        EXPECT_EQ(snapshot(folder.path()), before) << outputs;
    }
}

TEST(CliOutputs, GaRefusesOneFileForTwoOutputsOrForAnOutputAndItsResume) {   // F3
    pe::test::TemporaryFolder folder("out_ga_twice");
    const fs::path json = folder.path() / "x.json";
    const fs::path other_checkpoint = folder.path() / "earlier.ckpt";
    write(other_checkpoint, "an earlier run's checkpoint");
    const auto before = snapshot(folder.path());
    const auto same = run_cli(kQuickGa + " --out " + json.string() + " --checkpoint " + json.string());
    EXPECT_EQ(same.exit_code, 2) << same.output;
    EXPECT_NE(same.output.find("are the same file"), std::string::npos) << same.output;
    const auto resume = run_cli(kQuickGa + " --resume " + other_checkpoint.string() + " --checkpoint " +
                                (folder.path() / "new.ckpt").string() + " --out " + other_checkpoint.string());
    EXPECT_EQ(resume.exit_code, 2) << resume.output;
    EXPECT_NE(resume.output.find("is the input --resume"), std::string::npos) << resume.output;
    EXPECT_EQ(snapshot(folder.path()), before);
}

TEST(CliOutputs, GaAndQlCheckTheirOutputsBeforeTheRun) {   // minor: unwritable places failed after the run
    pe::test::TemporaryFolder folder("out_checked_first");
    const fs::path file = folder.path() / "a_file";
    write(file, "x");
    for (const std::string& bad : {"ga --backend cpu --mi 1000000 --ac 0 --out " + folder.path().string(),
                                   std::string("ga --backend cpu --mi 1000000 --ac 0 --out /proc/popengine.json"),
                                   "ga --backend cpu --mi 1000000 --ac 0 --checkpoint " + (file / "x.ckpt").string(),
                                   "ql --backend cpu --iterations 1000000 --out " + file.string(),
                                   "ql --backend cpu --iterations 1000000 --out " + (file / "sub").string()}) {
        const auto started = std::chrono::steady_clock::now();
        const auto run = run_cli(bad);
        EXPECT_EQ(run.exit_code, 2) << bad << ": " << run.output;
        EXPECT_LT(std::chrono::steady_clock::now() - started, std::chrono::seconds(20)) << bad << ": ran first";
        EXPECT_EQ(run.output.find("reference "), std::string::npos) << bad << ": no work was started";
    }
    EXPECT_EQ(read_all(file), "x");
}

TEST(CliOutputs, QlKeepsItsEarlierResultsWhenWritingFails) {   // F4
    pe::test::TemporaryFolder folder("out_ql_swap");
    const fs::path out = folder.path() / "ql";
    ASSERT_EQ(run_cli("ql --backend cpu --out " + out.string()).exit_code, 0);
    const auto before = snapshot(out);
    // A file size limit of 64 KiB stands in for a full disk: errors.csv and greedy_motion.csv fit, the Q tables
    // do not, so the write fails half-way (EFBIG; SIGXFSZ is ignored so the write returns the error).
    const fs::path log = folder.path() / "log";
    const std::string command = "trap '' XFSZ; ulimit -f 64; " + std::string(POPENGINE_CLI) +
                                " ql --backend cpu --seed 9 --characters 50 --q-tables --out " + out.string() + " >" +
                                log.string() + " 2>&1";
    const int status = std::system(command.c_str());
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_NE(WEXITSTATUS(status), 0) << read_all(log);
    EXPECT_NE(read_all(log).find("cannot write q_tables.csv of --out " + out.string()), std::string::npos) << read_all(log);
    EXPECT_EQ(read_all(log).find(".partial-"), std::string::npos) << "the staging folder is gone: " << read_all(log);
    fs::remove(log);
    EXPECT_EQ(snapshot(out), before) << "the earlier results are untouched";
    EXPECT_EQ(names_in(folder.path()), std::vector<std::string>{"ql"}) << "no temporary is left beside them";
}

// A process id no process can have (above the kernel's pid_max), for temporaries of a process that died.
std::string dead_pid() {
    std::ifstream in("/proc/sys/kernel/pid_max");
    long pid_max = 4194304;
    in >> pid_max;
    return std::to_string(pid_max + 1);
}

TEST(CliOutputs, StaleTemporariesOfDeadProcessesAreRemoved) {   // debris of kill -9
    pe::test::TemporaryFolder folder("out_stale");
    const fs::path json = folder.path() / "g.json";
    const fs::path results = folder.path() / "results";
    const std::string random = "-0123456789ab";   // a temporary's name: OUTPUT.tmpPID-R (12 hex digits)
    write(folder.path() / ("g.json.tmp" + dead_pid() + random), "half a result");
    write(folder.path() / ("g.json.tmp" + std::to_string(::getppid()) + random), "a live process's temporary");
    write(folder.path() / ("g.json.tmp" + dead_pid()), "not a name popengine makes: kept");
    const fs::path staging = folder.path() / ("results.partial-" + dead_pid() + random);
    fs::create_directories(staging);
    write(staging / ".popengine-results",
          "popengine results: popengine replaces this folder whole while it holds only these files\n");
    write(staging / "summary.json", "half a summary");
    const fs::path unmarked = folder.path() / ("results.previous-" + dead_pid() + random);
    fs::create_directories(unmarked);
    write(unmarked / "user.txt", "not popengine's: kept");
    ASSERT_EQ(run_cli(kQuickGa + " --out " + json.string()).exit_code, 0);
    ASSERT_EQ(run_cli(kQuickLearn + " --out " + results.string()).exit_code, 0);
    std::vector<std::string> expected = {"g.json", "g.json.tmp" + dead_pid(),
                                         "g.json.tmp" + std::to_string(::getppid()) + random, "results",
                                         "results.previous-" + dead_pid() + random};
    std::sort(expected.begin(), expected.end());
    EXPECT_EQ(names_in(folder.path()), expected);
    EXPECT_EQ(read_all(unmarked / "user.txt"), "not popengine's: kept");
}

// popengine started in the background, its output in `log`: the pid is popengine's own (sh execs it).
pid_t start_cli(const std::string& arguments, const fs::path& log) {
    const std::string command = "exec " + std::string(POPENGINE_CLI) + " " + arguments + " >" + log.string() + " 2>&1";
    const char* argv[] = {"/bin/sh", "-c", command.c_str(), nullptr};
    pid_t pid = -1;
    EXPECT_EQ(posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char**>(argv), environ), 0);
    return pid;
}

bool wait_for(const std::function<bool()>& done) {
    for (int tries = 0; tries < 600; ++tries) {
        if (done()) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return false;
}

bool has_temporary(const fs::path& folder) {
    for (const std::string& name : names_in(folder))
        if (name.find(".tmp") != std::string::npos || name.find(".partial-") != std::string::npos ||
            name.find(".previous-") != std::string::npos)
            return true;
    return false;
}

TEST(CliOutputs, SigintRemovesTheTemporariesAndKeepsTheLastCheckpoint) {
    pe::test::TemporaryFolder folder("out_sigint");
    const fs::path checkpoint = folder.path() / "run.ckpt";
    const fs::path log = folder.path().parent_path() / ("out_sigint_" + std::to_string(::getpid()) + ".log");
    const pid_t pid = start_cli("ga --backend cpu --population 64 --ac 0 --mi 10000000 --checkpoint-every 1 --checkpoint " +
                                    checkpoint.string() + " --out " + (folder.path() / "g.json").string(),
                                log);
    ASSERT_TRUE(wait_for([&] { return fs::exists(checkpoint); })) << read_all(log);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));   // a few checkpoints more, one maybe half-written
    ::kill(pid, SIGINT);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    const std::string output = read_all(log);
    fs::remove(log);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGINT) << output;
    EXPECT_NE(output.find("stopped by SIGINT"), std::string::npos) << output;
    EXPECT_EQ(names_in(folder.path()), std::vector<std::string>{"run.ckpt"});
    // The checkpoint is whole: reading it gets as far as comparing its generation with --mi.
    const auto resume = run_cli("ga --backend cpu --population 64 --ac 0 --mi 1 --resume " + checkpoint.string() +
                                " --out " + (folder.path() / "g.json").string());
    EXPECT_EQ(resume.exit_code, 2) << resume.output;
    EXPECT_NE(resume.output.find("is at generation"), std::string::npos) << resume.output;
}

TEST(CliOutputs, SigtermDuringLearnLeavesTheEarlierResultsAndNoTemporary) {
    pe::test::TemporaryFolder folder("out_sigterm");
    const fs::path out = folder.path() / "results";
    ASSERT_EQ(run_cli(kQuickLearn + " --out " + out.string()).exit_code, 0);
    const auto before = snapshot(out);
    const fs::path log = folder.path().parent_path() / ("out_sigterm_" + std::to_string(::getpid()) + ".log");
    const pid_t pid = start_cli("learn --backend cpu --ac 0 --mi 10000000 --out " + out.string(), log);
    ASSERT_TRUE(wait_for([&] { return has_temporary(folder.path()); })) << read_all(log);
    ::kill(pid, SIGTERM);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    const std::string output = read_all(log);
    fs::remove(log);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM) << output;
    EXPECT_EQ(names_in(folder.path()), std::vector<std::string>{"results"}) << output;
    EXPECT_EQ(snapshot(out), before);
}

// The user puts a file into the (empty) results folder while learn runs: the swap is refused at the end, the
// folder kept as the user left it, and the message names no temporary folder (it is gone).
TEST(CliOutputs, AResultsFolderFilledDuringTheRunIsLeftAsItIs) {
    pe::test::TemporaryFolder folder("out_filled");
    const fs::path out = folder.path() / "results";
    fs::create_directories(out);
    const fs::path log = folder.path().parent_path() / ("out_filled_" + std::to_string(::getpid()) + ".log");
    const pid_t pid = start_cli("learn --backend cpu --ac 0 --mi 3000 --out " + out.string(), log);   // ~5 s
    ASSERT_TRUE(wait_for([&] { return has_temporary(folder.path()); })) << read_all(log);
    write(out / "mine.txt", "written during the run");
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    const std::string output = read_all(log);
    fs::remove(log);
    ASSERT_TRUE(WIFEXITED(status)) << output;
    EXPECT_EQ(WEXITSTATUS(status), 2) << output;
    EXPECT_NE(output.find("was changed during the run"), std::string::npos) << output;
    EXPECT_EQ(output.find(".partial-"), std::string::npos) << output;
    EXPECT_EQ(snapshot(out), (std::map<std::string, std::string>{{"mine.txt", "written during the run"}}));
    EXPECT_EQ(names_in(folder.path()), std::vector<std::string>{"results"});
}

}  // namespace
