// GA checkpoints: a run of 2K generations equals a run of K resumed for K more, bit for bit on each backend; a
// checkpoint that is corrupt, truncated, of another version or from another run is refused with a clear message.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "errors.hpp"
#include "ga/checkpoint.hpp"
#include "ga/ga.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using pe::ga::Config;

using pe::test::read_file;
using pe::test::write_file;

// Two settings x 2 trials of 5 clustered populations; the motion error followed, so its curves are stored too.
Config config(std::uint32_t generations) {
    Config c;
    c.population = 24;
    c.settings = {{pe::ga::Pairing::tournament, pe::ga::Mating::two_point},
                  {pe::ga::Pairing::cost_weighted, pe::ga::Mating::blend}};
    c.trials = 2;
    c.max_generations = generations;
    c.acceptable_cost = 0.0;
    c.follow_motion_error = true;
    c.seed = 77;
    return c;
}

class Checkpoints : public testing::Test {
protected:
    void SetUp() override {
        folder_ = fs::temp_directory_path() / ("popengine_checkpoint_" + std::to_string(::getpid()));
        fs::create_directories(folder_);
    }
    void TearDown() override { fs::remove_all(folder_); }
    std::string path(const std::string& name) const { return (folder_ / name).string(); }

    fs::path folder_;
};

constexpr std::uint32_t kK = 3;

void expect_identical(const pe::ga::Result& a, const pe::ga::Result& b) {
    ASSERT_EQ(a.populations.size(), b.populations.size());
    for (std::size_t p = 0; p < a.populations.size(); ++p) {
        EXPECT_EQ(a.populations[p].generations, b.populations[p].generations) << "population " << p;
        EXPECT_EQ(a.populations[p].best_cost, b.populations[p].best_cost) << "population " << p;
        EXPECT_EQ(a.populations[p].best_cost_curve, b.populations[p].best_cost_curve) << "population " << p;
    }
    ASSERT_EQ(a.trials.size(), b.trials.size());
    for (std::size_t t = 0; t < a.trials.size(); ++t) {
        EXPECT_EQ(a.trials[t].steps, b.trials[t].steps) << "trial " << t;
        EXPECT_EQ(a.trials[t].cost, b.trials[t].cost) << "trial " << t;
        EXPECT_EQ(a.trials[t].cost_curve, b.trials[t].cost_curve) << "trial " << t;
        EXPECT_EQ(a.trials[t].learned.values, b.trials[t].learned.values) << "trial " << t;
        EXPECT_EQ(a.trials[t].motion_error, b.trials[t].motion_error) << "trial " << t;
        EXPECT_EQ(a.trials[t].motion_error_curve, b.trials[t].motion_error_curve) << "trial " << t;
    }
    EXPECT_EQ(a.evaluations, b.evaluations);
    EXPECT_EQ(a.bytes_to_backend, b.bytes_to_backend);
    EXPECT_EQ(a.bytes_from_backend, b.bytes_from_backend);
    EXPECT_EQ(a.migrants_moved, b.migrants_moved);
    EXPECT_EQ(a.migrants_sent, b.migrants_sent);
    EXPECT_EQ(a.migrants_received, b.migrants_received);
}

void resume_equals_uninterrupted(pe::Backend& backend, const fs::path& folder, std::uint32_t islands = 1) {
    const pe::motion::Reference reference = pe::test::walk_reference(5, 6);
    auto config = [&](std::uint32_t generations) {
        Config c = ::config(generations);
        c.islands.islands = islands;
        c.islands.period = 1;
        return c;
    };
    Config whole = config(2 * kK);
    whole.checkpoint_path = (folder / "whole.ckpt").string();
    whole.checkpoint_every = kK;
    const pe::ga::Result uninterrupted = pe::ga::run(backend, reference, whole);

    Config first = config(kK);
    first.checkpoint_path = (folder / "half.ckpt").string();
    first.checkpoint_every = kK;
    pe::ga::run(backend, reference, first);
    EXPECT_EQ(pe::ga::read_checkpoint(first.checkpoint_path).generation, kK);

    Config second = config(2 * kK);
    second.resume_from = first.checkpoint_path;
    second.checkpoint_path = (folder / "resumed.ckpt").string();
    const pe::ga::Result resumed = pe::ga::run(backend, reference, second);
    expect_identical(uninterrupted, resumed);
    if (islands > 1) {
        EXPECT_GT(uninterrupted.migrants_moved, 0u) << "the islands exchanged migrants";
    }
    // The final states, genes included, are the same bytes.
    EXPECT_EQ(read_file(folder / "resumed.ckpt"), read_file(folder / "whole.ckpt"));
}

TEST_F(Checkpoints, ResumedRunEqualsTheUninterruptedOneOnTheCpu) {
    auto cpu = pe::make_cpu_backend(0);
    resume_equals_uninterrupted(*cpu, folder_);
}

TEST_F(Checkpoints, ResumedRunEqualsTheUninterruptedOneOnVulkan) {
    auto vulkan = pe::make_vulkan_backend(std::nullopt);
    resume_equals_uninterrupted(*vulkan, folder_);
}

// Issue 27: a resumed run counted only the migrants moved after the checkpoint (25 where the whole run moved 50).
TEST_F(Checkpoints, AResumedIslandRunCountsEveryMigrant) {
    auto cpu = pe::make_cpu_backend(0);
    resume_equals_uninterrupted(*cpu, folder_, 2);
}

TEST_F(Checkpoints, WriteReplacesTheFileAndLeavesNoTemporary) {
    const pe::motion::Reference reference = pe::test::walk_reference(5, 6);
    auto cpu = pe::make_cpu_backend(0);
    Config c = config(2 * kK);
    c.checkpoint_path = path("run.ckpt");
    c.checkpoint_every = kK;
    pe::ga::run(*cpu, reference, c);
    EXPECT_EQ(pe::ga::read_checkpoint(c.checkpoint_path).generation, 2 * kK);
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(folder_)) files.push_back(entry.path());
    EXPECT_EQ(files, std::vector<fs::path>{fs::path(c.checkpoint_path)});
}

// Each damaged or foreign checkpoint is refused with an InputError whose message says what is wrong.
TEST_F(Checkpoints, DamagedOrForeignCheckpointsAreRefused) {
    const pe::motion::Reference reference = pe::test::walk_reference(5, 6);
    auto cpu = pe::make_cpu_backend(0);
    Config c = config(kK);
    c.checkpoint_path = path("good.ckpt");
    pe::ga::run(*cpu, reference, c);
    const std::string good = read_file(c.checkpoint_path);
    ASSERT_GT(good.size(), 100u);

    auto refused = [&](const std::string& bytes, Config resume, const std::string& expected) {
        write_file(path("bad.ckpt"), bytes);
        resume.resume_from = path("bad.ckpt");
        try {
            pe::ga::run(*cpu, reference, resume);
            ADD_FAILURE() << "accepted; expected: " << expected;
        } catch (const pe::InputError& error) {
            EXPECT_NE(std::string(error.what()).find(expected), std::string::npos) << error.what();
            EXPECT_NE(std::string(error.what()).find(path("bad.ckpt")), std::string::npos) << error.what();
        }
    };
    const Config same = config(2 * kK);
    std::string flipped = good;
    flipped[good.size() / 2] ^= 0x10;
    refused(flipped, same, "is corrupt: its checksum does not match");
    refused(good.substr(0, good.size() - 7), same, "is truncated or extended");
    std::string version = good;
    version[8] = 1;   // the version follows the 8-byte magic
    refused(version, same, "has format version 1; this popengine reads version " + std::to_string(pe::ga::kCheckpointVersion));
    refused("not a checkpoint at all, but long enough to hold a header", same, "is not a popengine GA checkpoint");
    Config other_seed = same;
    other_seed.seed = 78;
    refused(good, other_seed, "comes from another configuration or reference motion");
    Config other_population = same;
    other_population.population = 26;
    refused(good, other_population, "comes from another configuration or reference motion");
    Config other_islands = same;
    other_islands.islands.migrants = 2;   // the same shape of batch, another migration
    refused(good, other_islands, "comes from another configuration or reference motion");
    Config fewer_generations = config(kK - 1);
    refused(good, fewer_generations, "is at generation 3, beyond the maximum generations MI 2");

    // The header's size is checked against the file's before anything is read past it.
    std::string huge = good.substr(0, 32);
    huge[16] = 0, huge[20] = 1;   // payload length 2^32 + ...: bytes 16-23, little-endian
    refused(huge, same, "is truncated or extended: its header announces");
    ASSERT_EQ(::mkfifo(path("pipe").c_str(), 0644), 0);
    Config fifo = same;
    fifo.resume_from = path("pipe");
    try {
        pe::ga::run(*cpu, reference, fifo);
        ADD_FAILURE() << "a FIFO was read as a checkpoint";
    } catch (const pe::InputError& error) {
        EXPECT_NE(std::string(error.what()).find("it is a FIFO, not a checkpoint file"), std::string::npos) << error.what();
    }

    Config missing = same;
    missing.resume_from = path("missing.ckpt");
    EXPECT_THROW(pe::ga::run(*cpu, reference, missing), pe::InputError);
    Config no_folder = same;
    no_folder.checkpoint_path = path("no/such/folder/run.ckpt");
    EXPECT_THROW(pe::ga::run(*cpu, reference, no_folder), pe::InputError);

    // A different reference motion is another run too.
    pe::motion::Reference moved = reference;
    moved.values[3] += 1.0f;
    Config resume = same;
    resume.resume_from = c.checkpoint_path;
    EXPECT_THROW(pe::ga::run(*cpu, moved, resume), pe::InputError);
}

}  // namespace
