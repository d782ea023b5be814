// Work that does not fit memory is exit 3 whichever check finds it; a failed allocation (std::bad_alloc) names
// the bytes it asked for. Work past a device's limits is refused before the run.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "backend.hpp"
#include "test_support.hpp"

namespace {

// Under a 3 GB address-space limit, 25 clustered populations of 10^7 chromosomes x 6 genes ask for one
// 6e9-byte gene buffer: the CPU backend's check (physical memory) lets it through on a machine with more than
// 6 GB available, and the allocation fails. AddressSanitizer aborts on such a request instead of throwing,
// and needs terabytes of address space anyway.
TEST(CliMemory, AFailedAllocationIsExitThreeNamingTheBytes) {
#if defined(__SANITIZE_ADDRESS__)
    GTEST_SKIP() << "AddressSanitizer neither throws std::bad_alloc nor runs under an address-space limit";
#endif
    pe::test::TemporaryFolder folder("cli_memory");
    const std::filesystem::path out = folder.path() / "ga.json";
    const std::filesystem::path log = folder.path() / "log";
    const std::string command = "ulimit -v 3000000; " + std::string(POPENGINE_CLI) +
                                " ga --backend cpu --population 1e7 --mi 1 --out " + out.string() + " >" + log.string() + " 2>&1";
    const int status = std::system(command.c_str());
    std::ifstream in(log);
    const std::string output{std::istreambuf_iterator<char>(in), {}};
    ASSERT_TRUE(WIFEXITED(status)) << output;
    EXPECT_EQ(WEXITSTATUS(status), 3) << output;
    if (output.find("std::bad_alloc") != std::string::npos) {
        const std::string gene_bytes = std::to_string(25ull * 10'000'000ull * 6 * sizeof(float));
        EXPECT_NE(output.find("an allocation of " + gene_bytes + " bytes failed"), std::string::npos) << output;
    }
    EXPECT_FALSE(std::filesystem::exists(out));
}

// A chromosome longer than llvmpipe's shader loops allow: refused before the run (exit 2, the limit named, no
// result written), where it once gave silently wrong costs (the breed and cost over its first genes only).
TEST(CliMemory, AChromosomeLongerThanLlvmpipeRunsIsExitTwoNamingTheLimit) {
    if (pe::make_vulkan_backend(std::nullopt)->device_description().find("llvmpipe") == std::string::npos) {
        GTEST_SKIP() << "the limit is llvmpipe's; other devices run 30000 genes (tests/conformance_test.cpp)";
    }
    pe::test::TemporaryFolder folder("cli_long_chromosomes");
    const std::filesystem::path out = folder.path() / "ga.json";
    const auto [exit_code, output] =
        pe::test::run_cli("ga --backend vulkan --problem rastrigin --genes 30000 --population 4 --mi 1 --out " + out.string());
    EXPECT_EQ(exit_code, 2) << output;
    EXPECT_NE(output.find("30000 genes"), std::string::npos) << output;
    EXPECT_NE(output.find("65,535"), std::string::npos) << output;
    EXPECT_FALSE(std::filesystem::exists(out));
}

// The case: 25 trials of 25 clustered populations of 120000 (75 M slots of 6 genes). The memory check
// counts the breed records (32 bytes a slot) with the genes, 64 bytes a slot in all, so the batch is refused
// before anything is allocated (exit 3, the bytes named) where it once passed the check and failed allocating
// its records (exit 4).
TEST(CliMemory, AVulkanBatchWhoseRecordsDoNotFitIsExitThreeNamingTheBytes) {
    const std::uint64_t device_bytes = pe::make_vulkan_backend(std::nullopt)->limits().memory_bytes;
    if (device_bytes >= 75'000'000ull * 64) GTEST_SKIP() << "the device has room for the batch; it would run";
    pe::test::TemporaryFolder folder("cli_records");
    const std::filesystem::path out = folder.path() / "ga.json";
    const auto [exit_code, output] =
        pe::test::run_cli("ga --backend vulkan --population 120000 --trials 25 --mi 1 --out " + out.string());
    EXPECT_EQ(exit_code, 3) << output;
    EXPECT_NE(output.find("of breed records"), std::string::npos) << output;
    EXPECT_NE(output.find(std::to_string(device_bytes) + " bytes of device memory"), std::string::npos) << output;
    EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
