// The main job and the ga command as a user runs them: files written, errors named, nothing half-written.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>

#include <nlohmann/json.hpp>

#include "motion_skeletons.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;

const char* kQuick = "--backend cpu --mi 5 --population 16 --runs 4 --ql-iterations 3 --ql-steps 5";

TEST(CliLearn, WritesTheWholeResultsFolder) {
    pe::test::TemporaryFolder folder("learn_results");
    const fs::path out = folder.path() / "results";
    const pe::test::CommandResult run = pe::test::run_cli(std::string("learn ") + kQuick + " --out " + out.string());
    ASSERT_EQ(run.exit_code, 0) << run.output;
    for (const char* name : {"reference.csv", "ga_learned.csv", "ql_learned.csv", "reference_vs_learned.csv",
                             "error_per_iteration.csv", "error_per_iteration.svg", "reference_cycle.bvh",
                             "ga_learned.bvh", "ql_learned.bvh", "filmstrip.svg", "preview.svg", "summary.json"}) {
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
    // An earlier run's folder, which learn may replace: its marker lists the files that run wrote.
    std::ofstream(out / ".popengine-results")
        << "popengine results: popengine replaces this folder whole while it holds only these files\nearlier.txt\n";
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
    const nlohmann::json parsed = nlohmann::json::parse(std::ifstream(json));
    EXPECT_EQ(parsed.at("config").at("layout"), "clustered");
    EXPECT_EQ(parsed.at("config").at("chaining"), "original");   // popengine ga's default
    EXPECT_EQ(parsed.at("config").at("population"), 16);
    ASSERT_EQ(parsed.at("settings").size(), 5u);   // every pairing with blend
    EXPECT_EQ(parsed.at("trials").size(), 10u);    // two trials of each
    for (const nlohmann::json& trial : parsed.at("trials")) EXPECT_EQ(trial.at("cost_curve").size(), 4u) << trial;
}

// summary.json's GA curve (the best trial at each generation) and error_per_iteration.csv's hold the same floats:
// the JSON's must read back to exactly the float the CSV (9 significant digits, enough for any float) holds.
TEST(CliLearn, SummaryJsonNumbersReadBackExactly) {
    pe::test::TemporaryFolder folder("learn_json");
    const fs::path out = folder.path() / "results";
    ASSERT_EQ(pe::test::run_cli(std::string("learn ") + kQuick + " --out " + out.string()).exit_code, 0);
    const nlohmann::json summary = nlohmann::json::parse(std::ifstream(out / "summary.json"));
    EXPECT_EQ(summary.at("frames"), 25);
    EXPECT_EQ(summary.at("ga").at("population"), 16);
    const nlohmann::json& curve = summary.at("ga").at("error_curve_best");
    std::ifstream csv(out / "error_per_iteration.csv");
    std::string line;
    std::getline(csv, line);   // the header
    for (std::size_t i = 0; i < curve.size(); ++i) {
        ASSERT_TRUE(std::getline(csv, line));
        const std::string after_iteration = line.substr(line.find(',') + 1);   // ga_error_best,ga_error_mean,...
        EXPECT_EQ(float(curve[i].get<double>()), std::strtof(after_iteration.c_str(), nullptr)) << "iteration " << i;
    }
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

// With no cycle flags, learn uses the heel strikes inspect reports and says so in summary.json.
TEST(CliLearn, SummaryRecordsTheDetectedCycle) {
    pe::test::TemporaryFolder folder("learn_cycle");
    const fs::path out = folder.path() / "results";
    const pe::test::CommandResult run = pe::test::run_cli(std::string("learn ") + kQuick + " --out " + out.string());
    ASSERT_EQ(run.exit_code, 0) << run.output;
    const nlohmann::json inspected = nlohmann::json::parse(pe::test::run_cli("inspect --json").output);
    const nlohmann::json cycle = nlohmann::json::parse(std::ifstream(out / "summary.json")).at("cycle");
    EXPECT_EQ(cycle.at("start_row"), inspected.at("cycle").at("start_row"));
    EXPECT_EQ(cycle.at("end_row"), inspected.at("cycle").at("end_row"));
    EXPECT_EQ(cycle.at("method").get<std::string>().rfind("detected: left heel strike", 0), 0u) << cycle;
    EXPECT_TRUE(cycle.at("t_pose_row_0").get<bool>());
    EXPECT_EQ(cycle.at("channels_method"), "detected");
}

TEST(CliLearn, GivenRowsFarFromOneStrideAreLearnedWithAWarning) {
    pe::test::TemporaryFolder folder("learn_half");
    const fs::path out = folder.path() / "results";
    const pe::test::CommandResult run =
        pe::test::run_cli(std::string("learn ") + kQuick + " --cycle-start 55 --cycle-end 120 --out " + out.string());
    ASSERT_EQ(run.exit_code, 0) << run.output;
    EXPECT_NE(run.output.find("warning: the cycle rows span 65 rows"), std::string::npos) << run.output;
    const nlohmann::json cycle = nlohmann::json::parse(std::ifstream(out / "summary.json")).at("cycle");
    EXPECT_EQ(cycle.at("method"), "given");
    EXPECT_EQ(cycle.at("end_row"), 120);
    const pe::test::CommandResult alone = pe::test::run_cli(std::string("learn ") + kQuick + " --cycle-start 55 --out " + out.string());
    EXPECT_EQ(alone.exit_code, 2) << alone.output;
    EXPECT_NE(alone.output.find("together"), std::string::npos) << alone.output;
}

// A Z-up, six-channel, UpperLeg_L-named copy of the walk without its T-pose row, its left hip crossing +-180:
// learn with no flags maps its channels and cycle, and the reference it learns is the bundled one's (the left hip
// 180 degrees apart, mod 360; the rows one earlier).
TEST(CliLearn, LearnsAGeneratedSkeletonWithNoFlags) {
    pe::test::TemporaryFolder folder("learn_generated");
    const fs::path bvh = folder.path() / "walk.bvh";
    pe::motion::write_bvh_file(bvh.string(), pe::test::z_up(pe::test::six_channels_per_joint(pe::test::renamed(
                                                 pe::test::without_row_0(pe::test::across_180(pe::test::bundled_walk_file(), "LeftUpLeg")),
                                                 pe::test::upper_leg_name))));
    const fs::path out = folder.path() / "results";
    const pe::test::CommandResult run =
        pe::test::run_cli(std::string("learn ") + kQuick + " --bvh " + bvh.string() + " --out " + out.string());
    ASSERT_EQ(run.exit_code, 0) << run.output;
    EXPECT_EQ(run.output.find("warning"), std::string::npos) << run.output;
    const nlohmann::json summary = nlohmann::json::parse(std::ifstream(out / "summary.json"));
    EXPECT_EQ(summary.at("channels"), nlohmann::json({"Hips.Xposition", "Hips.Zposition", "UpperLeg_L.Yrotation",
                                                      "UpperLeg_R.Yrotation", "LowerLeg_L.Yrotation", "LowerLeg_R.Yrotation"}));
    EXPECT_FALSE(summary.at("cycle").at("t_pose_row_0").get<bool>());
    const nlohmann::json bundled = nlohmann::json::parse(pe::test::run_cli("inspect --json").output);
    EXPECT_EQ(summary.at("cycle").at("start_row").get<int>() + 1, bundled.at("cycle").at("start_row").get<int>());
    const pe::motion::Reference generated = pe::motion::read_reference_csv_file((out / "reference.csv").string());
    pe::motion::ReferenceSpec spec;
    spec.cycle_start_row = bundled.at("cycle").at("start_row").get<double>();
    spec.cycle_end_row = bundled.at("cycle").at("end_row").get<double>();
    const pe::motion::Reference original = pe::motion::extract_reference(pe::test::bundled_walk_file(), spec);
    for (std::uint32_t f = 0; f < original.frames; ++f)
        for (std::uint32_t t = 0; t < 6; ++t) {
            const float difference = generated.value(f, t) - original.value(f, t);
            EXPECT_NEAR(t == 2 ? std::abs(std::remainder(difference, 360.0f)) : difference, t == 2 ? 180.0f : 0.0f, 1e-3f)
                << "frame " << f << " channel " << t;
        }
    // No wrap flips: every rotation moves less than 90 degrees a frame (the bundled walk's largest step is ~25;
    // a flip through the short way round +-180 would be over 180).
    for (const char* name : {"reference_cycle.bvh", "ga_learned.bvh", "ql_learned.bvh"}) {
        const pe::motion::Clip clip = pe::motion::read_bvh_file((out / name).string());
        std::uint32_t column = 0;
        for (const pe::motion::Joint& joint : clip.joints)
            for (pe::motion::Channel channel : joint.channels) {
                for (std::uint32_t row = 1; row < clip.frame_count && channel >= pe::motion::Channel::Xrotation; ++row)
                    EXPECT_LT(std::abs(clip.value(row, column) - clip.value(row - 1, column)), 90.0f)
                        << name << " " << joint.name << " row " << row;
                ++column;
            }
    }
}

// preview.svg loops the three clips at the source's frame rate: one discrete visibility animation per shown frame
// and clip, each lasting the cycle (131 rows x 0.0083333 s).
TEST(CliLearn, PreviewAnimatesEveryFrameOfTheThreeClipsOverOneCycle) {
    pe::test::TemporaryFolder folder("learn_preview");
    const fs::path out = folder.path() / "results";
    ASSERT_EQ(pe::test::run_cli(std::string("learn ") + kQuick + " --out " + out.string()).exit_code, 0);
    std::ifstream in(out / "preview.svg");
    const std::string svg((std::istreambuf_iterator<char>(in)), {});
    std::size_t animations = 0;
    for (std::size_t at = svg.find("<animate "); at != std::string::npos; at = svg.find("<animate ", at + 1)) {
        ++animations;
        EXPECT_EQ(svg.compare(svg.find("dur=\"", at), 13, "dur=\"1.0917s\""), 0) << svg.substr(at, 200);
    }
    EXPECT_EQ(animations, 3u * 44u);   // the cycle's 131 source rows at 120 fps, every third shown: 0, 3, ... 129
    EXPECT_EQ(svg.find("NaN"), std::string::npos);
}

// The fair table: both controllers as many runs, each one's best and mean, the budget in error terms, and
// Figure 8's sum as the mean x frames x channels.
TEST(CliLearn, BothControllersRunAsManyRunsAndReportBestAndMean) {
    pe::test::TemporaryFolder folder("learn_fair");
    const fs::path out = folder.path() / "results";
    const pe::test::CommandResult run = pe::test::run_cli(std::string("learn ") + kQuick + " --out " + out.string());
    ASSERT_EQ(run.exit_code, 0) << run.output;
    EXPECT_NE(run.output.find("controller, 4 runs each"), std::string::npos) << run.output;
    const nlohmann::json summary = nlohmann::json::parse(std::ifstream(out / "summary.json"));
    for (const char* controller : {"ga", "ql"}) {
        const nlohmann::json& c = summary.at(controller);
        const std::vector<double> errors = c.at("final_errors").get<std::vector<double>>();
        ASSERT_EQ(errors.size(), 4u) << controller;
        EXPECT_EQ(c.at("motion_error_best").get<double>(), *std::min_element(errors.begin(), errors.end())) << controller;
        EXPECT_NEAR(c.at("motion_error_mean").get<double>(), (errors[0] + errors[1] + errors[2] + errors[3]) / 4, 1e-9);
        EXPECT_GT(c.at("budget_error_terms_per_run").get<double>(), 0) << controller;
    }
    // QL: 3 iterations x 5 steps x 25 frames x 6 channels rewards per character.
    EXPECT_EQ(summary.at("ql").at("budget_error_terms_per_run").get<double>(), 3 * 5 * 25 * 6);
    std::ifstream csv(out / "error_per_iteration.csv");
    std::string line;
    std::getline(csv, line);
    EXPECT_EQ(line, "iteration,ga_error_best,ga_error_mean,ql_error_best,ql_error_mean,ga_sum_best,ga_sum_mean,"
                    "ql_sum_best,ql_sum_mean");
    std::getline(csv, line);   // iteration 0: the GA's initial population, no QL measurement
    std::getline(csv, line);   // iteration 1
    std::vector<double> cells;
    std::stringstream fields(line);
    for (std::string field; std::getline(fields, field, ',');) cells.push_back(std::stod(field));
    ASSERT_EQ(cells.size(), 9u) << line;
    for (std::size_t k = 1; k <= 4; ++k) EXPECT_NEAR(cells[k + 4], cells[k] * 25 * 6, 1e-6 * cells[k + 4]) << line;
    EXPECT_EQ(pe::test::run_cli(std::string("learn ") + kQuick + " --trials 3 --out " + out.string()).exit_code, 2);
}

// The loop closes: in the written BVHs, each learned channel's step from the last frame back to the first (plus
// the stride for the forward translation, taken from the input file's own rows) is at most the reference
// cycle's largest frame-to-frame step of that channel, read from the written reference_cycle.bvh.
void expect_loops(const fs::path& input, const fs::path& out) {
    const nlohmann::json summary = nlohmann::json::parse(std::ifstream(out / "summary.json"));
    const std::vector<std::string> channels = summary.at("channels").get<std::vector<std::string>>();
    EXPECT_EQ(summary.at("loop_closure").at("carried"), nlohmann::json({true, false, false, false, false, false}));
    const pe::motion::Clip original = pe::motion::read_bvh_file(input.string());
    const pe::motion::Clip reference = pe::motion::read_bvh_file((out / "reference_cycle.bvh").string());
    const int start_row = summary.at("cycle").at("start_row").get<int>(), end_row = summary.at("cycle").at("end_row").get<int>();
    for (const char* name : {"ga_learned.bvh", "ql_learned.bvh"}) {
        const pe::motion::Clip learned = pe::motion::read_bvh_file((out / name).string());
        ASSERT_EQ(learned.frame_count, std::uint32_t(end_row - start_row)) << "one row per source row of the cycle";
        EXPECT_EQ(learned.frame_time, original.frame_time);
        for (std::size_t t = 0; t < channels.size(); ++t) {
            const std::string joint = channels[t].substr(0, channels[t].find('.'));
            const std::string channel = channels[t].substr(channels[t].find('.') + 1);
            const int column = reference.channel_index(joint, channel);
            ASSERT_GE(column, 0) << channels[t];
            float normal = 0;
            for (std::uint32_t row = 1; row < reference.frame_count; ++row)
                normal = std::max(normal, std::abs(reference.value(row, column) - reference.value(row - 1, column)));
            const float stride = t == 0 ? original.value(end_row, column) - original.value(start_row, column) : 0.0f;
            const float seam = learned.value(0, column) + stride - learned.value(learned.frame_count - 1, column);
            EXPECT_LE(std::abs(seam), normal) << name << " " << channels[t];
        }
    }
}

TEST(CliLearn, TheLearnedClipsLoopOnTheBundledWalk) {
    pe::test::TemporaryFolder folder("learn_loop");
    const fs::path out = folder.path() / "results";
    ASSERT_EQ(pe::test::run_cli(std::string("learn ") + kQuick + " --out " + out.string()).exit_code, 0);
    expect_loops(fs::path(POPENGINE_DATA_DIR) / "cmu_07_01_walk.bvh", out);
}

TEST(CliLearn, TheLearnedClipsLoopOnAGeneratedSkeleton) {
    pe::test::TemporaryFolder folder("learn_loop_generated");
    const fs::path bvh = folder.path() / "walk.bvh";
    pe::motion::write_bvh_file(bvh.string(), pe::test::z_up(pe::test::six_channels_per_joint(pe::test::renamed(
                                                 pe::test::without_row_0(pe::test::across_180(pe::test::bundled_walk_file(), "LeftUpLeg")),
                                                 pe::test::mixamo_name))));
    const fs::path out = folder.path() / "results";
    ASSERT_EQ(pe::test::run_cli(std::string("learn ") + kQuick + " --bvh " + bvh.string() + " --out " + out.string()).exit_code, 0);
    expect_loops(bvh, out);
    for (const char* picture : {"filmstrip.svg", "preview.svg"})   // Z up: the walker still stands
        EXPECT_GT(pe::test::first_skeleton_aspect(out / picture), 1.2) << picture;
}

// Each controller's written best run (its loop closed) keeps the pelvis height `height_channel` within half the
// reference's range of it on average, measured on the results folder's reference_vs_learned.csv.
void expect_hip_height_within_half_its_range(const fs::path& out, const std::string& height_channel) {
    std::ifstream rows(out / "reference_vs_learned.csv");
    std::vector<double> reference, ga, ql;
    for (std::string line; std::getline(rows, line);) {
        std::vector<std::string> cells;
        std::stringstream fields(line);
        for (std::string field; std::getline(fields, field, ',');) cells.push_back(field);
        if (cells.size() == 5 && cells[1] == height_channel) {
            reference.push_back(std::stod(cells[2]));
            ga.push_back(std::stod(cells[3]));
            ql.push_back(std::stod(cells[4]));
        }
    }
    ASSERT_EQ(reference.size(), 25u) << height_channel;
    const double range = *std::max_element(reference.begin(), reference.end()) - *std::min_element(reference.begin(), reference.end());
    for (const auto& [name, learned] : {std::pair{"GA", &ga}, std::pair{"QL", &ql}}) {
        double error = 0;
        for (std::size_t f = 0; f < reference.size(); ++f) error += std::abs((*learned)[f] - reference[f]);
        error /= double(reference.size()) * range;
        std::cout << name << " written clip: " << height_channel << " error / range " << error << "\n";
        EXPECT_LT(error, 0.5) << name;
    }
}

// The done-when for the written clips, with the main job's own settings (25 runs, the paper's N, MI, AC,
// learned chaining), on the bundled walk and on a generated skeleton (Z up, UpperLeg_L names, no T-pose row, a
// hip crossing +-180) learned with no flags.
TEST(CliLearn, TheWrittenClipsKeepTheHipHeightWithinHalfItsRange) {
    pe::test::TemporaryFolder folder("learn_hip_height");
    const fs::path bundled = folder.path() / "bundled";
    const pe::test::CommandResult run = pe::test::run_cli("learn --backend cpu --out " + bundled.string());
    ASSERT_EQ(run.exit_code, 0) << run.output;
    expect_hip_height_within_half_its_range(bundled, "Hips.Yposition");

    const fs::path bvh = folder.path() / "walk.bvh";
    pe::motion::write_bvh_file(bvh.string(), pe::test::z_up(pe::test::six_channels_per_joint(pe::test::renamed(
                                                 pe::test::without_row_0(pe::test::across_180(pe::test::bundled_walk_file(), "LeftUpLeg")),
                                                 pe::test::upper_leg_name))));
    const fs::path generated = folder.path() / "generated";
    const pe::test::CommandResult learned =
        pe::test::run_cli("learn --backend cpu --bvh " + bvh.string() + " --out " + generated.string());
    ASSERT_EQ(learned.exit_code, 0) << learned.output;
    expect_hip_height_within_half_its_range(generated, "Hips.Zposition");
}

}  // namespace

namespace {

// A channel given in --channels that never moves is refused, naming it; the same rig learns with no flags.
TEST(CliLearn, AGivenConstantChannelIsRefused) {
    pe::test::TemporaryFolder folder("learn_constant");
    const fs::path out = folder.path() / "results";
    const fs::path bandai = fs::path(POPENGINE_TEST_DATA_DIR) / "bandai2_walk_active_001.bvh";
    const pe::test::CommandResult run = pe::test::run_cli(
        std::string("learn ") + kQuick + " --bvh " + bandai.string() +
        " --channels joint_Root.Zposition,Hips.Yposition,UpperLeg_L.Yrotation --out " + out.string());
    EXPECT_EQ(run.exit_code, 2) << run.output;
    EXPECT_NE(run.output.find("--channels joint_Root.Zposition is 0 on every motion row"), std::string::npos) << run.output;
    EXPECT_FALSE(fs::exists(out));
}

// With the cycle rows given, a clip with no full cycle of its own learns without the "no cycle" warning, which
// inspect prints; without them, learn refuses it.
TEST(CliLearn, GivenCycleRowsNeedNoDetectedCycle) {
    pe::test::TemporaryFolder folder("learn_given_cycle");
    pe::motion::Clip clip = pe::test::bundled_walk_file();
    clip.frame_count = 151;   // one heel strike of each foot
    clip.motion.resize(std::size_t(151) * clip.channel_count());
    const fs::path bvh = folder.path() / "short.bvh";
    pe::motion::write_bvh_file(bvh.string(), clip);
    const std::string inspected = pe::test::run_cli("inspect " + bvh.string()).output;
    EXPECT_NE(inspected.find("warning: no regular gait cycle found"), std::string::npos) << inspected;
    const pe::test::CommandResult run = pe::test::run_cli(std::string("learn ") + kQuick + " --bvh " + bvh.string() +
                                                          " --cycle-start 20 --cycle-end 140 --out " +
                                                          (folder.path() / "results").string());
    EXPECT_EQ(run.exit_code, 0) << run.output;
    EXPECT_EQ(run.output.find("cycle found"), std::string::npos) << run.output;
    const pe::test::CommandResult none = pe::test::run_cli(std::string("learn ") + kQuick + " --bvh " + bvh.string() +
                                                           " --out " + (folder.path() / "none").string());
    EXPECT_EQ(none.exit_code, 2) << none.output;
    EXPECT_NE(none.output.find("no regular gait cycle found"), std::string::npos) << none.output;
}

}  // namespace
