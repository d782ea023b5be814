// Device faults as a user meets them: no loader, no device, work larger than the device, a single buffer over the
// allocation limit, a population over the largest buffer, a lost device. Each must give a clear message and a
// non-zero exit code from the CLI, and a lost device must keep what was computed (the last checkpoint).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "backend.hpp"
#include "errors.hpp"
#include "ga/checkpoint.hpp"
#include "test_support.hpp"
#include "vulkan/context.hpp"

namespace {

namespace fs = std::filesystem;

// A folder of its own for each test (ctest runs tests in parallel processes), removed afterwards.
class Faults : public testing::Test {
protected:
    void SetUp() override {
        folder_ = fs::temp_directory_path() / ("popengine_faults_" + std::to_string(::getpid()));
        fs::create_directories(folder_);
    }
    void TearDown() override { fs::remove_all(folder_); }

    struct Outcome {
        int exit_code;
        std::string out;
        std::string err;
    };
    // Runs `environment popengine arguments` with stdout and stderr captured apart.
    Outcome cli(const std::string& environment, const std::string& arguments) const {
        const fs::path out = folder_ / "stdout.txt";
        const fs::path err = folder_ / "stderr.txt";
        const std::string command = environment + " " + POPENGINE_CLI + " " + arguments + " >" + out.string() + " 2>" +
                                    err.string();
        const int status = std::system(command.c_str());
        Outcome outcome{WIFEXITED(status) ? WEXITSTATUS(status) : -1, read(out), read(err)};
        fs::remove(out);
        fs::remove(err);
        return outcome;
    }
    static std::string read(const fs::path& path) {
        std::ifstream in(path, std::ios::binary);
        return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    }
    std::string path(const std::string& name) const { return (folder_ / name).string(); }

    fs::path folder_;
};

// A GA small enough for seconds on lavapipe: 3 frames, 16 chromosomes, every generation run.
const std::string kSmallGa = "ga --frames 3 --population 16 --ac 0 ";

TEST_F(Faults, NoLoaderVulkanExitsFourWithAMessage) {
    const Outcome run = cli("POPENGINE_VULKAN_LOADER=/nonexistent/libvulkan.so.1",
                            kSmallGa + "--backend vulkan --out " + path("ga.json"));
    EXPECT_EQ(run.exit_code, 4);
    EXPECT_NE(run.err.find("no Vulkan loader could be opened (/nonexistent/libvulkan.so.1)"), std::string::npos) << run.err;
    EXPECT_NE(run.err.find("--backend cpu"), std::string::npos) << run.err;
    EXPECT_FALSE(fs::exists(path("ga.json")));
}

TEST_F(Faults, NoLoaderAutoFallsBackToTheCpuWithOneLine) {
    const Outcome run = cli("POPENGINE_VULKAN_LOADER=/nonexistent/libvulkan.so.1",
                            kSmallGa + "--mi 2 --backend auto --out " + path("ga.json"));
    EXPECT_EQ(run.exit_code, 0) << run.err;
    EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
    EXPECT_NE(run.err.find("using the CPU backend"), std::string::npos) << run.err;
    EXPECT_TRUE(fs::exists(path("ga.json")));
}

// The loader without a driver: VK_ICD_FILENAMES (VK_DRIVER_FILES for newer loaders) names none that exists.
TEST_F(Faults, NoDeviceVulkanExitsFourAndAutoFallsBack) {
    const std::string no_driver = "VK_ICD_FILENAMES=/nonexistent.json VK_DRIVER_FILES=/nonexistent.json";
    const Outcome vulkan = cli(no_driver, kSmallGa + "--backend vulkan --out " + path("ga.json"));
    EXPECT_EQ(vulkan.exit_code, 4);
    EXPECT_NE(vulkan.err.find("found no Vulkan driver"), std::string::npos) << vulkan.err;
    EXPECT_FALSE(fs::exists(path("ga.json")));
    const Outcome automatic = cli(no_driver, kSmallGa + "--mi 2 --backend auto --out " + path("ga.json"));
    EXPECT_EQ(automatic.exit_code, 0) << automatic.err;
    EXPECT_NE(automatic.err.find("using the CPU backend"), std::string::npos) << automatic.err;
}

TEST_F(Faults, BatchLargerThanTheDeviceIsRefusedBeforeAllocating) {
    auto vulkan = pe::make_vulkan_backend(std::nullopt);
    const std::uint64_t device_bytes = vulkan->limits().memory_bytes;
    // 10^4 populations of 96000 x 150 genes: 576 GB of genes. N is a multiple of every tile width (8 to 64), so
    // the bytes needed do not depend on the width the device's subgroup chooses.
    const pe::BatchShape shape{10000, 96000, 150};
    const pe::Targets targets = pe::test::random_targets(shape.populations, 150, 6, 1, 1);
    const std::uint64_t needed = pe::batch_bytes(shape, targets);
    ASSERT_GT(needed, device_bytes);
    try {
        vulkan->create_batch(shape, targets);
        FAIL() << "a batch of " << needed << " bytes was accepted";
    } catch (const pe::ResourceError& error) {
        const std::string message = error.what();
        EXPECT_NE(message.find(std::to_string(needed) + " bytes"), std::string::npos) << message;
        EXPECT_NE(message.find(std::to_string(device_bytes) + " bytes"), std::string::npos) << message;
    }
}

TEST_F(Faults, BatchLargerThanTheDeviceExitsThreeFromTheCli) {
    // 1000 trials x 10^7 chromosomes x 150 genes (the whole 25-frame motion): 6 TB, refused from the shape.
    const Outcome run = cli("", "ga --backend vulkan --layout whole --trials 1000 --population 10000000 --out " + path("ga.json"));
    EXPECT_EQ(run.exit_code, 3);
    EXPECT_NE(run.err.find("1000 populations x 10000000 x 150 genes needs at least 6"), std::string::npos) << run.err;
    EXPECT_NE(run.err.find("the vulkan backend has"), std::string::npos) << run.err;
    EXPECT_FALSE(fs::exists(path("ga.json")));
}

TEST_F(Faults, BufferOverTheLargestAllocationIsAClearError) {
    pe::vk::Context context;
    const std::uint64_t limit = context.device_info().max_allocation_bytes;
    try {
        pe::vk::Buffer buffer(context, limit + 1, pe::vk::MemoryUse::device);
        FAIL() << "a buffer over maxMemoryAllocationSize was made";
    } catch (const pe::vk::Error& error) {
        EXPECT_EQ(error.result(), VK_ERROR_OUT_OF_DEVICE_MEMORY);
        const std::string message = error.what();
        EXPECT_NE(message.find(std::to_string(limit + 1) + " bytes"), std::string::npos) << message;
        EXPECT_NE(message.find(std::to_string(limit) + " bytes"), std::string::npos) << message;
    }
}

// A population may span several storage bindings (the conformance table's "split" cases), but mating reads
// across a whole population through its buffer's address, so a population over the largest buffer is refused,
// naming the limit and the way out. The allocation seam makes the limit small enough to reach.
TEST_F(Faults, GaPopulationOverTheLargestBufferIsAResourceError) {
    const std::uint32_t genes = 6;
    const std::uint32_t chromosomes = 1000;
    const std::uint64_t buffer = std::uint64_t(chromosomes) * genes * 4 / 2;
    setenv("POPENGINE_CAP_ALLOCATION_BYTES", std::to_string(buffer).c_str(), 1);
    auto vulkan = pe::make_vulkan_backend(std::nullopt);
    auto batch = vulkan->create_batch({1, chromosomes, genes}, pe::test::random_targets(1, genes, 6, 1, 1));
    unsetenv("POPENGINE_CAP_ALLOCATION_BYTES");
    pe::GaParameters parameters;
    parameters.seed = 1;
    parameters.populations = {{pe::Mating::two_point, -1.0f, 0, pe::mutation_threshold(0.05)}};
    parameters.gene_ranges.assign(6, 1.0f);
    try {
        vulkan->set_ga_parameters(*batch, parameters);   // refused when the GA is set up, before any work
        FAIL() << "a GA over a population larger than one buffer was accepted";
    } catch (const pe::ResourceError& error) {
        const std::string message = error.what();
        EXPECT_NE(message.find("largest buffer of " + std::to_string(buffer) + " bytes"), std::string::npos) << message;
        EXPECT_NE(message.find("--backend cpu"), std::string::npos) << message;
    }
}

// lavapipe cannot lose its device: the hook in vulkan/sequence.cpp reports VK_ERROR_DEVICE_LOST from every
// submission after the first N. The run stops with exit 4 and the message; its last checkpoint holds an even
// generation (written every 2), and resuming from it ends exactly where the uninterrupted run ends.
TEST_F(Faults, LostDeviceExitsFourAndKeepsTheLastCheckpoint) {
    const std::string ga = kSmallGa + "--backend vulkan --mi 8 --checkpoint-every 2 ";
    // Submissions on lavapipe: 2 initial rounds, 1 initial write, then 1 per generation: generation 5 is lost.
    const Outcome lost = cli("POPENGINE_INJECT_DEVICE_LOST_AFTER=7",
                             ga + "--checkpoint " + path("run.ckpt") + " --out " + path("lost.json"));
    EXPECT_EQ(lost.exit_code, 4);
    EXPECT_NE(lost.err.find("VK_ERROR_DEVICE_LOST"), std::string::npos) << lost.err;
    EXPECT_NE(lost.err.find("--resume " + path("run.ckpt")), std::string::npos) << lost.err;
    EXPECT_FALSE(fs::exists(path("lost.json")));
    const pe::ga::Checkpoint kept = pe::ga::read_checkpoint(path("run.ckpt"));
    EXPECT_EQ(kept.generation, 4u);

    const Outcome resumed = cli("", ga + "--resume " + path("run.ckpt") + " --checkpoint " + path("run.ckpt") +
                                        " --out " + path("resumed.json"));
    ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
    const Outcome whole = cli("", ga + "--checkpoint " + path("whole.ckpt") + " --out " + path("whole.json"));
    ASSERT_EQ(whole.exit_code, 0) << whole.err;
    EXPECT_EQ(pe::ga::read_checkpoint(path("run.ckpt")).generation, 8u);
    EXPECT_EQ(read(path("run.ckpt")), read(path("whole.ckpt")));
}

}  // namespace
