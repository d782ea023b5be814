// QL checkpoints: a run checkpointed at iteration k and resumed to the end equals the uninterrupted run bit for
// bit on each backend; corrupt, truncated, foreign and other-run checkpoints are refused with a clear message
// (exit 2 from the CLI), and a checkpoint never lands on an input.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "backend.hpp"
#include "errors.hpp"
#include "ga/checkpoint.hpp"
#include "ql/checkpoint.hpp"
#include "ql/ql.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using pe::ql::Config;
using pe::ql::Result;

using pe::test::read_file;
using pe::test::write_file;

// B = 11 leaves a partial Vulkan workgroup; exploration falls over the run, so every iteration differs.
Config config() {
    Config c;
    c.characters = 11;
    c.iterations = 6;
    c.steps = 9;
    c.epsilon_first = 0.4f;
    c.epsilon_last = 0.05f;
    c.seed = 0x5eedull;
    c.keep_q_tables = true;
    return c;
}

struct Stopped {};

// The run with checkpoints every `every` iterations, stopped (as by a crash) once `stop` iterations are done.
void run_until(pe::Backend& backend, const Config& base, const fs::path& checkpoint, std::uint32_t every,
               std::uint32_t stop) {
    Config c = base;
    c.checkpoint_path = checkpoint.string();
    c.checkpoint_every = every;
    EXPECT_THROW(pe::ql::run(backend, pe::ql::synthetic_walk(25), c,
                             [&](std::uint32_t done) {
                                 if (done == stop) throw Stopped{};
                             }),
                 Stopped);
}

TEST(QlCheckpoint, ResumedRunEqualsTheUninterruptedOneOnBothBackends) {
    pe::test::TemporaryFolder folder("popengine_ql_checkpoint");
    const fs::path checkpoint = folder.path() / "run.qlckpt";
    std::vector<std::unique_ptr<pe::Backend>> backends;
    backends.push_back(pe::make_cpu_backend(0));
    backends.push_back(pe::make_vulkan_backend(std::nullopt));
    for (auto& backend : backends) {
        SCOPED_TRACE(backend->name());
        const Result whole = pe::ql::run(*backend, pe::ql::synthetic_walk(25), config());
        // Stopped after 5 iterations, the last checkpoint is the 4th's.
        run_until(*backend, config(), checkpoint, 2, 5);
        EXPECT_EQ(pe::ql::read_checkpoint(checkpoint.string()).iterations_done, 4u);
        Config resumed = config();
        resumed.resume_from = checkpoint.string();
        const Result rest = pe::ql::run(*backend, pe::ql::synthetic_walk(25), resumed);
        EXPECT_EQ(rest.q_tables, whole.q_tables);
        EXPECT_EQ(rest.greedy_actions, whole.greedy_actions);
        EXPECT_EQ(rest.character_errors, whole.character_errors);
        EXPECT_EQ(rest.error_mean, whole.error_mean);
        EXPECT_EQ(rest.best_character, whole.best_character);
        EXPECT_EQ(rest.q_updates, whole.q_updates / 3);   // 2 of the 6 iterations learned after the resume
    }
}

// The message of the InputError that resuming from `path` with `c` throws.
std::string refusal(const fs::path& path, Config c = config()) {
    c.resume_from = path.string();
    auto cpu = pe::make_cpu_backend(0);
    try {
        pe::ql::run(*cpu, pe::ql::synthetic_walk(25), c);
    } catch (const pe::InputError& error) {
        return error.what();
    }
    return "(accepted)";
}

TEST(QlCheckpoint, BadCheckpointsAreRefusedSayingWhy) {
    pe::test::TemporaryFolder folder("popengine_ql_checkpoint_bad");
    const fs::path good = folder.path() / "good", bad = folder.path() / "bad";
    auto cpu = pe::make_cpu_backend(0);
    run_until(*cpu, config(), good, 2, 2);
    const std::string bytes = read_file(good);

    std::string flipped = bytes;
    flipped[bytes.size() / 2] ^= 0x10;
    write_file(bad, flipped);
    EXPECT_NE(refusal(bad).find("is corrupt: its checksum"), std::string::npos) << refusal(bad);
    write_file(bad, bytes.substr(0, bytes.size() - 7));
    EXPECT_NE(refusal(bad).find("truncated"), std::string::npos) << refusal(bad);
    std::string other_version = bytes;
    other_version[8] = 9;
    write_file(bad, other_version);
    EXPECT_NE(refusal(bad).find("format version 9"), std::string::npos) << refusal(bad);
    write_file(bad, "a text file, not a checkpoint at all\n");
    EXPECT_NE(refusal(bad).find("is not a popengine QL checkpoint"), std::string::npos) << refusal(bad);
    // A GA checkpoint has the same framing and another magic.
    pe::ga::Checkpoint ga_checkpoint;
    pe::ga::write_checkpoint(bad.string(), ga_checkpoint);
    EXPECT_NE(refusal(bad).find("is not a popengine QL checkpoint"), std::string::npos) << refusal(bad);

    Config other_seed = config();
    other_seed.seed = 1;
    EXPECT_NE(refusal(good, other_seed).find("comes from another configuration"), std::string::npos);
    Config other_iterations = config();
    other_iterations.iterations = 7;   // another exploration schedule
    EXPECT_NE(refusal(good, other_iterations).find("comes from another configuration"), std::string::npos);
    EXPECT_EQ(read_file(good), bytes);      // refusing reads only
}

TEST(QlCheckpointCli, ResumesToTheSameFilesAndRefusesBadPaths) {
    pe::test::TemporaryFolder folder("popengine_ql_checkpoint_cli");
    const std::string dir = folder.path().string();
    const std::string run = "ql --backend cpu --synthetic --characters 3 --iterations 4 --steps 5 --q-tables ";
    ASSERT_EQ(pe::test::run_cli(run + "--out " + dir + "/whole").exit_code, 0);
    // A checkpoint after 2 iterations (and the last), kept aside, then resumed to the end.
    ASSERT_EQ(pe::test::run_cli(run + "--checkpoint " + dir + "/c --checkpoint-every 2").exit_code, 0);
    auto cpu = pe::make_cpu_backend(0);
    Config half;
    half.characters = 3;
    half.iterations = 4;
    half.steps = 5;
    half.checkpoint_path = dir + "/half";
    half.checkpoint_every = 2;
    EXPECT_THROW(pe::ql::run(*cpu, pe::ql::synthetic_walk(25), half,
                             [](std::uint32_t done) {
                                 if (done == 3) throw Stopped{};
                             }),
                 Stopped);
    const pe::test::CommandResult resumed = pe::test::run_cli(run + "--resume " + dir + "/half --out " + dir + "/resumed");
    ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
    for (const char* file : {"errors.csv", "greedy_motion.csv", "q_tables.csv"}) {
        SCOPED_TRACE(file);
        EXPECT_EQ(read_file(folder.path() / "resumed" / file), read_file(folder.path() / "whole" / file));
    }

    write_file(folder.path() / "corrupt", read_file(folder.path() / "half").substr(0, 40));
    const pe::test::CommandResult corrupt = pe::test::run_cli(run + "--resume " + dir + "/corrupt");
    EXPECT_EQ(corrupt.exit_code, 2);
    EXPECT_NE(corrupt.output.find("truncated"), std::string::npos) << corrupt.output;
    const pe::test::CommandResult foreign = pe::test::run_cli(run + "--seed 3 --resume " + dir + "/half");
    EXPECT_EQ(foreign.exit_code, 2);
    EXPECT_NE(foreign.output.find("another configuration"), std::string::npos) << foreign.output;

    // A checkpoint is never written over an input or into the results folder.
    const std::string reference = dir + "/walk.csv";
    write_file(reference, "not read: the paths are refused first\n");
    const std::string before = read_file(reference);
    const pe::test::CommandResult over_input =
        pe::test::run_cli("ql --backend cpu --reference-csv " + reference + " --checkpoint " + reference);
    EXPECT_EQ(over_input.exit_code, 2) << over_input.output;
    EXPECT_EQ(read_file(reference), before);
    EXPECT_EQ(pe::test::run_cli(run + "--out " + dir + "/whole --checkpoint " + dir + "/whole/c").exit_code, 2);
}

}  // namespace
