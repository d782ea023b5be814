// Every numeric and choice flag of popengine ga and popengine ql given a bad value: exit code 2, a message that
// names the flag, and nothing written (neither the results nor a checkpoint).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace {

namespace fs = std::filesystem;

struct BadValue {
    std::string command;    // ga or ql
    std::string flag;       // without the leading --
    std::string value;
    std::string named;      // what the message must contain; empty: "--" + flag
};

std::ostream& operator<<(std::ostream& out, const BadValue& bad) {
    return out << bad.command << " --" << bad.flag << " " << bad.value;
}

const std::vector<BadValue> kBadValues = {
    {"ga", "population", "3", ""},
    {"ga", "population", "many", ""},
    {"ga", "keep", "1.5", ""},
    {"ga", "keep", "0", ""},
    {"ga", "keep", "0.001", ""},          // keeps 0 of 320
    {"ga", "keep", "half", ""},
    {"ga", "oversample", "0", ""},
    {"ga", "oversample", "2.5", ""},
    {"ga", "pairing", "sideways", ""},
    {"ga", "pairing", ",", ""},
    {"ga", "mating", "cloning", ""},
    {"ga", "blend-rate", "1.5", ""},
    {"ga", "blend-rate", "some", ""},
    {"ga", "mutation-rate", "-0.1", ""},
    {"ga", "mutation-rate", "1.5", ""},
    {"ga", "mutation-rate", "nan", ""},
    {"ga", "tournament-size", "0", ""},
    {"ga", "tournament-size", "161", ""},  // more than the 160 kept
    {"ga", "ac", "-1", ""},
    {"ga", "ac", "inf", ""},
    {"ga", "mi", "0", ""},
    {"ga", "mi", "ten", ""},
    {"ga", "trials", "0", ""},
    {"ga", "layout", "spiral", ""},
    {"ga", "cost", "mse", ""},
    {"ga", "seed", "-1", ""},
    {"ga", "seed", "1e-3", ""},           // not a whole number (1e3 is one)
    {"ga", "checkpoint-every", "0", ""},
    {"ga", "checkpoint", "/nonexistent/run.ckpt", ""},
    {"ga", "resume", "/nonexistent/run.ckpt", ""},
    {"ga", "frames", "0", ""},
    {"ga", "cycle-start", "-1", ""},
    {"ga", "cycle-end", "10", ""},          // before the default start, row 55
    {"ga", "backend", "cuda", ""},
    {"ga", "device", "-1", ""},
    {"ql", "characters", "0", ""},
    {"ql", "characters", "x", ""},
    {"ql", "iterations", "0", ""},
    {"ql", "steps", "0", ""},
    {"ql", "alpha", "2", ""},
    {"ql", "alpha", "0", "--alpha must be in (0, 1], got 0"},
    {"ql", "gamma", "-0.5", ""},
    {"ql", "gamma", "1", "--gamma must be in [0, 1), got 1"},
    {"ga", "keep", "1", "--keep must be in (0, 1), got 1"},
    {"ga", "seed", "9.3e18", "--seed must be in [0, 9.2e+18], got 9.3e18"},
    {"ga", "seed", "1e19", "--seed must be in [0, 9.2e+18], got 1e19"},   // beyond any 64-bit integer
    {"ga", "seed", "9200000000000000001", "--seed must be in [0, 9.2e+18]"},
    {"ql", "lambda", "1.01", ""},
    {"ql", "epsilon-first", "2", ""},
    {"ql", "epsilon-last", "-1", ""},
    {"ql", "translation-actions", "1", ""},
    {"ql", "rotation-actions", "1", ""},
    {"ql", "seed", "-1", ""},
    {"ql", "frames", "0", ""},
    {"ql", "cycle-start", "x", ""},
    {"ql", "backend", "cuda", ""},
    {"ql", "device", "-1", ""},
};

class BadFlagValue : public testing::TestWithParam<BadValue> {
protected:
    void SetUp() override {
        folder_ = fs::temp_directory_path() / ("popengine_cli_params_" + std::to_string(::getpid()));
        fs::create_directories(folder_);
    }
    void TearDown() override { fs::remove_all(folder_); }
    fs::path folder_;
};

TEST_P(BadFlagValue, ExitsTwoNamingTheFlagAndWritesNothing) {
    const BadValue& bad = GetParam();
    const fs::path err = fs::temp_directory_path() / ("popengine_cli_params_" + std::to_string(::getpid()) + ".err");
    // ga writes a JSON file and a checkpoint, ql a folder: all inside folder_, which must stay empty.
    const std::string outputs = bad.command == "ga"
                                    ? " --out " + (folder_ / "ga.json").string() + " --checkpoint " + (folder_ / "ga.ckpt").string()
                                    : " --out " + (folder_ / "ql").string();
    // The bad value comes last: a flag given twice takes its last value.
    const std::string command = std::string(POPENGINE_CLI) + " " + bad.command + " --backend cpu" + outputs + " --" +
                                bad.flag + " '" + bad.value + "' >/dev/null 2>" + err.string();
    const int status = std::system(command.c_str());
    std::ifstream in(err);
    const std::string message{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    fs::remove(err);
    ASSERT_TRUE(WIFEXITED(status)) << command;
    EXPECT_EQ(WEXITSTATUS(status), 2) << command << "\n" << message;
    EXPECT_NE(message.find(bad.named.empty() ? "--" + bad.flag : bad.named), std::string::npos) << message;
    EXPECT_TRUE(fs::is_empty(folder_)) << "something was written in " << folder_;
}

std::string case_name(const testing::TestParamInfo<BadValue>& info) {
    std::string name = info.param.command + "_" + info.param.flag + "_" + std::to_string(info.index);
    for (char& c : name) {
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    }
    return name;
}

INSTANTIATE_TEST_SUITE_P(CliParams, BadFlagValue, testing::ValuesIn(kBadValues), case_name);

// --help prints each range as the checks apply it: ends left out in parentheses.
TEST(CliParams, HelpPrintsTheRangesTheChecksApply) {
    const fs::path out = fs::temp_directory_path() / ("popengine_cli_help_" + std::to_string(::getpid()));
    ASSERT_EQ(std::system((std::string(POPENGINE_CLI) + " ql --help >" + out.string()).c_str()), 0);
    std::ifstream in(out);
    const std::string help{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    fs::remove(out);
    EXPECT_NE(help.find("--alpha N  in (0, 1]"), std::string::npos) << help;
    EXPECT_NE(help.find("--gamma N  in [0, 1)"), std::string::npos) << help;
    EXPECT_NE(help.find("--seed N  in [0, 9.2e+18]"), std::string::npos) << help;
}

// --help prints ranges as 1e+08; an integer flag takes a whole number written that way, exactly (9.2e+18 is
// the seed's largest, 9200000000000000000).
TEST(CliParams, IntegerFlagsTakeWholeNumbersInExponentForm) {
    const fs::path folder = fs::temp_directory_path() / ("popengine_cli_exponent_" + std::to_string(::getpid()));
    fs::create_directories(folder);
    for (const auto& [seed, expected] : {std::pair{"1.5e1", 15ull}, {"9.2e+18", 9200000000000000000ull}, {"9.2e18", 9200000000000000000ull}}) {
        const std::string command = std::string(POPENGINE_CLI) + " ga --backend cpu --population 1e2 --mi 2.0e0 --seed " +
                                    seed + " --out " + (folder / "ga.json").string() + " >/dev/null 2>&1";
        const int status = std::system(command.c_str());
        ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << command;
        const nlohmann::json config = nlohmann::json::parse(std::ifstream(folder / "ga.json")).at("config");
        EXPECT_EQ(config.at("population"), 100);
        EXPECT_EQ(config.at("max_generations"), 2);
        EXPECT_EQ(config.at("seed").get<std::uint64_t>(), expected) << seed;
    }
    fs::remove_all(folder);
}

}  // namespace
