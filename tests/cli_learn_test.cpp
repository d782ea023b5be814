// The main job and the ga command as a user runs them: files written, errors named, nothing half-written.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;

const char* kQuick = "--backend cpu --mi 5 --population 16 --ql-characters 4 --ql-iterations 3 --ql-steps 5";

TEST(CliLearn, WritesTheWholeResultsFolder) {
    pe::test::TemporaryFolder folder("learn_results");
    const fs::path out = folder.path() / "results";
    const pe::test::CommandResult run = pe::test::run_cli(std::string("learn ") + kQuick + " --out " + out.string());
    ASSERT_EQ(run.exit_code, 0) << run.output;
    for (const char* name : {"reference.csv", "ga_learned.csv", "ql_learned.csv", "reference_vs_learned.csv",
                             "error_per_iteration.csv", "error_per_iteration.svg", "reference_cycle.bvh",
                             "ga_learned.bvh", "ql_learned.bvh", "filmstrip.svg", "summary.json"}) {
        EXPECT_TRUE(fs::exists(out / name)) << name;
    }
    EXPECT_NE(run.output.find("motion error"), std::string::npos) << run.output;
    std::ifstream rows(out / "reference_vs_learned.csv");
    int lines = 0;
    for (std::string line; std::getline(rows, line);) ++lines;
    EXPECT_EQ(lines, 1 + 25 * 6);   // header, then every frame x channel of the bundled walk
    // The learned GA walk is a BVH that popengine reads back.
    const pe::test::CommandResult again = pe::test::run_cli(std::string("ga --backend cpu --mi 2 --population 8 --bvh ") +
                                                            (out / "ga_learned.bvh").string() + " --cycle-start 5 --cycle-end 24 --frames 5 --out " +
                                                            (folder.path() / "ga.json").string());
    EXPECT_EQ(again.exit_code, 0) << again.output;
}

TEST(CliLearn, AFailedRunLeavesTheExistingResultsAlone) {
    pe::test::TemporaryFolder folder("learn_keep");
    const fs::path out = folder.path() / "results";
    fs::create_directories(out);
    std::ofstream(out / "earlier.txt") << "an earlier run's results";
    const fs::path broken = folder.path() / "broken.bvh";
    std::ofstream(broken) << "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n";
    const pe::test::CommandResult run =
        pe::test::run_cli(std::string("learn ") + kQuick + " --bvh " + broken.string() + " --out " + out.string());
    EXPECT_EQ(run.exit_code, 2) << run.output;
    EXPECT_NE(run.output.find("line"), std::string::npos) << run.output;
    EXPECT_TRUE(fs::exists(out / "earlier.txt"));
    EXPECT_EQ(std::distance(fs::directory_iterator(folder.path()), fs::directory_iterator()), 2) << "no partial folder is left";
}

TEST(CliLearn, AnUnwritableResultsFolderIsRefusedBeforeLearning) {
    pe::test::TemporaryFolder folder("learn_unwritable");
    const fs::path file = folder.path() / "a_file";
    std::ofstream(file) << "not a folder";
    const pe::test::CommandResult run = pe::test::run_cli(std::string("learn ") + kQuick + " --out " + (file / "results").string());
    EXPECT_EQ(run.exit_code, 2) << run.output;
    EXPECT_NE(run.output.find("cannot create the results folder"), std::string::npos) << run.output;
    EXPECT_EQ(run.output.find("GA generation"), std::string::npos) << "no learning started";
}

TEST(CliGa, PrintsThePapersTableAndWritesJson) {
    pe::test::TemporaryFolder folder("ga_json");
    const fs::path json = folder.path() / "ga.json";
    const pe::test::CommandResult run = pe::test::run_cli("ga --backend cpu --pairing all --mating blend --trials 2 "
                                                          "--population 16 --mi 3 --out " + json.string());
    ASSERT_EQ(run.exit_code, 0) << run.output;
    for (const char* pairing : {"top-bottom", "random", "rank-weighted", "cost-weighted", "tournament"}) {
        EXPECT_NE(run.output.find(pairing), std::string::npos) << pairing;
    }
    std::ifstream in(json);
    const std::string text((std::istreambuf_iterator<char>(in)), {});
    EXPECT_NE(text.find("\"settings\": ["), std::string::npos);
    EXPECT_NE(text.find("\"layout\": \"clustered\""), std::string::npos);
}

TEST(CliGa, UnknownStrategiesAndImpossibleValuesExitTwoAndWriteNothing) {
    pe::test::TemporaryFolder folder("ga_bad");
    const fs::path json = folder.path() / "ga.json";
    for (const std::string bad : {"--pairing roulette", "--mating sbx", "--population 3", "--keep 0.004",
                                  "--mutation-rate 1.5", "--blend-rate 2", "--ac -1", "--tournament-size 1000"}) {
        const pe::test::CommandResult run = pe::test::run_cli("ga --backend cpu " + bad + " --out " + json.string());
        EXPECT_EQ(run.exit_code, 2) << bad << ": " << run.output;
        EXPECT_FALSE(run.output.empty()) << bad;
        EXPECT_FALSE(fs::exists(json)) << bad;
    }
}

}  // namespace
