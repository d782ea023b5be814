// Backend::op_times() and popengine ga --profile: the ops a GA run made, counted against the calls its config
// implies (oversample scoring rounds + one write for init, MI breeds, each in two halves where the backend breeds
// apart from the host and two populations run, MI / period migrations), and times that are
// non-negative and fit inside the run's wall time, on both backends (Vulkan: lavapipe, under validation).
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "backend.hpp"
#include "cli/json.hpp"
#include "ga/ga.hpp"
#include "ga/problem.hpp"
#include "test_support.hpp"

namespace {

using pe::Op;

// Clock reads of two clocks (host and device) at the edges of an interval may disagree by this much.
constexpr double kSlackSeconds = 2e-3;

// A benchmark never reaches AC 0, so every generation breeds; two islands in a ring migrate every period.
pe::ga::Config profiled_config() {
    pe::ga::Config config;
    config.population = 40;
    config.oversample = 3;
    config.max_generations = 12;
    config.acceptable_cost = 0.0;
    config.islands.islands = 2;
    config.islands.period = 5;
    return config;
}

// "vulkan_halves": Vulkan breeding in two halves, as on a GPU (lavapipe's default is one submission).
std::unique_ptr<pe::Backend> backend_named(const std::string& name) {
    if (name == "cpu") return pe::make_cpu_backend(2);
    if (name == "vulkan_halves") setenv("POPENGINE_VULKAN_OVERLAP", "1", 1);
    auto backend = pe::make_vulkan_backend(std::nullopt);
    unsetenv("POPENGINE_VULKAN_OVERLAP");
    return backend;
}

// The profiled run's two islands breed in two halves where the backend overlaps host and device (Vulkan on a
// GPU).
std::uint64_t breed_calls(const pe::Backend& backend, const pe::ga::Config& config) {
    return std::uint64_t(config.max_generations) * (backend.breeds_apart_from_host() ? 2 : 1);
}

double sum(const pe::OpTimes& times, double pe::OpTime::*field) {
    double total = 0;
    for (const pe::OpTime& op : times.ops) total += op.*field;
    return total;
}

class Profile : public testing::TestWithParam<std::string> {
protected:
    void TearDown() override { unsetenv("POPENGINE_VULKAN_NO_TIMESTAMPS"); }
};

TEST_P(Profile, CountsTheOpsTheRunMadeAndFitsTheirTimesInItsWallTime) {
    auto backend = backend_named(GetParam());
    for (const pe::OpTime& op : backend->op_times().ops) EXPECT_EQ(op.calls, 0u);
    const pe::ga::Config config = profiled_config();
    const pe::ga::Result result = pe::ga::run(*backend, pe::ga::benchmark_problem("sphere", 8), config);
    const pe::OpTimes times = backend->op_times();

    EXPECT_EQ(times.clock, GetParam() == "cpu" ? "host timer" : "device timestamps");
    if (GetParam() == "vulkan_halves") {
        ASSERT_TRUE(backend->breeds_apart_from_host());
    }
    EXPECT_EQ(times[Op::init].calls, config.oversample + 1u);
    EXPECT_EQ(times[Op::breed].calls, breed_calls(*backend, config));
    EXPECT_EQ(times[Op::migrate].calls, config.max_generations / config.islands.period);
    EXPECT_EQ(times[Op::evaluate].calls, 0u);
    EXPECT_GE(times[Op::transfer].calls, 1u);   // at least the result's best chromosomes
    // Kernels ran for these, so both clocks saw time pass (a transfer may be a mapped read: 0 s of device time).
    EXPECT_GT(times[Op::init].seconds, 0.0);
    EXPECT_GT(times[Op::breed].seconds, 0.0);
    for (std::size_t i = 0; i < pe::kOpCount; ++i) {
        const pe::OpTime& op = times.ops[i];
        SCOPED_TRACE(pe::to_string(Op(i)));
        EXPECT_GE(op.seconds, 0.0);
        EXPECT_GE(op.host_seconds, 0.0);
        // The device runs an op's work between its submission and its fence, inside the host's call; but a
        // breed in halves runs while the host pairs and ranks, outside the breed calls.
        if (!(Op(i) == Op::breed && backend->breeds_apart_from_host())) {
            EXPECT_LE(op.seconds, op.host_seconds + kSlackSeconds);
        }
        EXPECT_LE(op.seconds, result.seconds + kSlackSeconds);
    }
    EXPECT_LE(sum(times, &pe::OpTime::host_seconds), result.seconds + kSlackSeconds);
    EXPECT_LE(sum(times, &pe::OpTime::seconds), result.seconds + kSlackSeconds);
}

TEST_P(Profile, TimesAddUpOverTheBackendsLife) {
    auto backend = backend_named(GetParam());
    const pe::ga::Config config = profiled_config();
    pe::ga::run(*backend, pe::ga::benchmark_problem("sphere", 8), config);
    const pe::OpTimes first = backend->op_times();
    pe::ga::run(*backend, pe::ga::benchmark_problem("sphere", 8), config);
    const pe::OpTimes both = backend->op_times();
    for (std::size_t i = 0; i < pe::kOpCount; ++i) {
        EXPECT_EQ(both.ops[i].calls, 2 * first.ops[i].calls) << pe::to_string(Op(i));
        EXPECT_GE(both.ops[i].host_seconds, first.ops[i].host_seconds) << pe::to_string(Op(i));
    }
}

INSTANTIATE_TEST_SUITE_P(Backends, Profile, testing::Values("cpu", "vulkan", "vulkan_halves"),
                         [](const testing::TestParamInfo<std::string>& info) { return info.param; });

// A queue family without timestamps (the seam stands in for one): the Vulkan backend says so and times on the
// host, so each op's seconds are its host seconds.
TEST(ProfileFallback, VulkanWithoutTimestampsTimesOnTheHostAndSaysSo) {
    setenv("POPENGINE_VULKAN_NO_TIMESTAMPS", "1", 1);
    auto backend = pe::make_vulkan_backend(std::nullopt);
    unsetenv("POPENGINE_VULKAN_NO_TIMESTAMPS");
    pe::ga::run(*backend, pe::ga::benchmark_problem("sphere", 8), profiled_config());
    const pe::OpTimes times = backend->op_times();
    EXPECT_EQ(times.clock, "host timer (the compute queue family has no timestamps)");
    EXPECT_EQ(times[Op::breed].calls, breed_calls(*backend, profiled_config()));
    for (const pe::OpTime& op : times.ops) EXPECT_EQ(op.seconds, op.host_seconds);
}

class CliProfile : public testing::TestWithParam<std::string> {};

// popengine ga --profile prints the table after the results; the JSON's op_seconds holds the same ops.
TEST_P(CliProfile, PrintsTheTableAndWritesOpSeconds) {
    const pe::test::TemporaryFolder folder("popengine_cli_profile");
    const std::string json_path = (folder.path() / "ga.json").string();
    const auto run = pe::test::run_cli("ga --problem sphere --genes 8 --population 40 --oversample 2 --mi 7 --backend " +
                                       GetParam() + " --profile --out " + json_path);
    ASSERT_EQ(run.exit_code, 0) << run.output;
    const std::size_t table = run.output.find("profile (op clock: ");
    ASSERT_NE(table, std::string::npos) << run.output;
    EXPECT_LT(run.output.find("random"), table) << "the profile follows the result table";
    // Rows start with the op, then its calls right-aligned in 8 columns after a 10-column name.
    const std::vector<std::string> rows = {"\ninit" + std::string(13, ' ') + "3", "\nbreed" + std::string(12, ' ') + "7",
                                           "\nrest ", "\nrun "};
    for (const std::string& row : rows) {
        EXPECT_NE(run.output.find(row, table), std::string::npos) << row << " in\n" << run.output;
    }
    EXPECT_EQ(run.output.find("\nmigrate", table), std::string::npos) << "an op that never ran has no row";

    std::ifstream in(json_path);
    const pe::cli::Json json = pe::cli::Json::parse(in);
    const pe::cli::Json& ops = json.at("op_seconds");
    EXPECT_EQ(ops.at("init").at("calls"), 3);
    EXPECT_EQ(ops.at("breed").at("calls"), 7);
    EXPECT_FALSE(ops.contains("migrate"));
    double inside = 0;
    for (const char* op : {"init", "breed", "transfer"}) inside += ops.at(op).at("host_seconds").get<double>();
    EXPECT_NEAR(ops.at("rest_seconds").get<double>(), json.at("seconds").get<double>() - inside, 1e-9);
    EXPECT_GE(ops.at("rest_seconds").get<double>(), -kSlackSeconds);
}

TEST(CliProfile, NoTableWithoutTheFlag) {
    const pe::test::TemporaryFolder folder("popengine_cli_no_profile");
    const auto run = pe::test::run_cli("ga --problem sphere --genes 8 --population 40 --mi 3 --backend cpu --out " +
                                       (folder.path() / "ga.json").string());
    ASSERT_EQ(run.exit_code, 0) << run.output;
    EXPECT_EQ(run.output.find("profile (op clock"), std::string::npos) << run.output;
}

INSTANTIATE_TEST_SUITE_P(Backends, CliProfile, testing::Values("cpu", "vulkan"),
                         [](const testing::TestParamInfo<std::string>& info) { return info.param; });

}  // namespace
