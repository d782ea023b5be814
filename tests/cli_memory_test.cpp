// Work that does not fit memory is exit 3 whichever check finds it; a failed allocation (std::bad_alloc) names
// the bytes it asked for.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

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

}  // namespace
