// The text readers' caps (motion/bvh.hpp, TextLimits): an endless or binary input stops with an error naming
// the cap, within bounded memory (F6: `--bvh /dev/zero` grew to 8 GB in 25 s).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <streambuf>
#include <string>

#include "errors.hpp"
#include "motion/bvh.hpp"
#include "motion/reference.hpp"
#include "test_support.hpp"

namespace {

using pe::motion::TextLimits;

// An input that never ends: the same byte for ever, as /dev/zero or `yes ''` into a FIFO.
class Endless : public std::streambuf {
public:
    explicit Endless(char byte) { buffer_.assign(4096, byte); }

protected:
    int_type underflow() override {
        setg(buffer_.data(), buffer_.data(), buffer_.data() + buffer_.size());
        return traits_type::to_int_type(buffer_[0]);
    }

private:
    std::string buffer_;
};

std::string error_of(const std::function<void()>& read) {
    try {
        read();
    } catch (const pe::InputError& error) {
        return error.what();
    }
    return "no error";
}

TEST(BoundedInput, ABvhLineOverTheCapIsRefusedNamingIt) {
    std::istringstream in("HIERARCHY\n" + std::string((1 << 20) + 1, 'x') + "\n");
    EXPECT_EQ(error_of([&] { pe::motion::read_bvh(in); }),
              "line 2 is longer than 1048576 bytes, the most a line of a motion file may hold");
}

TEST(BoundedInput, ABvhWordOverTheCapIsRefusedNamingIt) {
    std::istringstream in("HIERARCHY\nROOT " + std::string(1025, 'a') + "\n{\n");
    const std::string error = error_of([&] { pe::motion::read_bvh(in); });
    EXPECT_NE(error.find("line 2: the word 'aaaa"), std::string::npos) << error;
    EXPECT_NE(error.find("is longer than 1024 bytes"), std::string::npos) << error;
}

TEST(BoundedInput, AWordAtTheCapIsRead) {
    const std::string name(1024, 'j');
    std::istringstream in("HIERARCHY\nROOT " + name + "\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\nMOTION\nFrames: 1\n"
                          "Frame Time: 0.1\n5\n");
    EXPECT_EQ(pe::motion::read_bvh(in).joints.at(0).name, name);
}

TEST(BoundedInput, AnEndlessInputStopsAtTheFileCap) {
    TextLimits limits;
    limits.file_bytes = 1 << 16;
    for (char byte : {'\n', ' '}) {   // endless blank lines, and one endless blank line
        Endless endless(byte);
        std::istream in(&endless);
        limits.line_bytes = byte == ' ' ? limits.file_bytes * 2 : limits.line_bytes;
        const std::string error = error_of([&] { pe::motion::read_bvh(in, limits); });
        EXPECT_NE(error.find("the input goes on past 65536 bytes"), std::string::npos) << error;
        Endless csv_endless(byte);
        std::istream csv_in(&csv_endless);
        const std::string csv_error = error_of([&] { pe::motion::read_reference_csv(csv_in, limits); });
        EXPECT_NE(csv_error.find("the input goes on past 65536 bytes"), std::string::npos) << csv_error;
    }
}

TEST(BoundedInput, ReferenceCsvCapsLinesAndFields) {
    std::istringstream long_line("a,b\n" + std::string((1 << 20) + 1, '1') + "\n");
    EXPECT_EQ(error_of([&] { pe::motion::read_reference_csv(long_line); }),
              "line 2 is longer than 1048576 bytes, the most a line of a motion file may hold");
    std::istringstream long_field("a," + std::string(2000, 'b') + "\n");
    EXPECT_NE(error_of([&] { pe::motion::read_reference_csv(long_field); }).find("is longer than 1024 bytes"),
              std::string::npos);
}

// The CLI on /dev/zero under a 2 GiB address-space limit: it must stop with exit 2 naming the cap, quickly.
// AddressSanitizer reserves terabytes of address space up front, so the limit cannot apply to its builds.
TEST(BoundedInput, DevZeroStopsWithinTwoGigabytesOfAddressSpace) {
#if defined(__SANITIZE_ADDRESS__)
    GTEST_SKIP() << "an address-space limit cannot apply under AddressSanitizer";
#endif
    for (const std::string input : {"--bvh /dev/zero", "--reference-csv /dev/zero"}) {
        const auto started = std::chrono::steady_clock::now();
        const std::string out =
            (std::filesystem::temp_directory_path() / ("bounded_" + std::to_string(::getpid()) + ".json")).string();
        const std::string log = out + ".log";
        const std::string limited = "ulimit -v 2097152; " + std::string(POPENGINE_CLI) + " ga --backend cpu " + input +
                                    " --out " + out + " >" + log + " 2>&1";
        const int status = std::system(("bash -c '" + limited + "'").c_str());
        std::ifstream in(log);
        const std::string output{std::istreambuf_iterator<char>(in), {}};
        std::filesystem::remove(log);
        ASSERT_TRUE(WIFEXITED(status)) << output;
        EXPECT_EQ(WEXITSTATUS(status), 2) << input << ": " << output;
        EXPECT_NE(output.find("longer than 1048576 bytes"), std::string::npos) << input << ": " << output;
        EXPECT_LT(std::chrono::steady_clock::now() - started, std::chrono::seconds(30)) << input;
        EXPECT_FALSE(std::filesystem::exists(out));
    }
}

}  // namespace
