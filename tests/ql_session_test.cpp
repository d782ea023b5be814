// QL sessions (host/backend_ql.hpp): a run stepped one iteration at a time through a session equals one
// learn_ql call bit for bit on each backend, and nothing crosses to the host between steps; ql::run reads the Q
// tables only for checkpoints and, where kept, at the end, never per iteration, and each error row once; bad steps
// are refused; QL's host-memory rule counts the results and the CPU session's tables together.
#include <gtest/gtest.h>

#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <stdexcept>
#include <string>

#include "backend.hpp"
#include "ql/ql.hpp"
#include "test_support.hpp"

namespace {

using pe::test::both_backends;

// 20 frames of 3 random walks; the transformations have 9, 5 and 2 actions, so tables are padded.
pe::QlProblem problem() {
    std::mt19937 rng(16);
    std::uniform_real_distribution<float> step(-2.0f, 2.0f);
    pe::QlProblem p;
    p.frames = 20;
    p.transforms = 3;
    p.max_actions = 9;
    p.start = {1.0f, -3.0f, 0.5f};
    for (std::uint32_t f = 0; f < p.frames; ++f)
        for (std::uint32_t t = 0; t < p.transforms; ++t)
            p.original.push_back((f ? p.original[(f - 1) * p.transforms + t] : p.start[t]) + step(rng));
    p.action_counts = {9, 5, 2};
    for (std::uint32_t t = 0; t < p.transforms; ++t)
        for (std::uint32_t a = 0; a < p.max_actions; ++a)
            p.action_values.push_back(a < p.action_counts[t] ? -2.0f + 4.0f * float(a) / float(p.action_counts[t] - 1) : 0.0f);
    return p;
}

// B = 11 leaves a partial Vulkan workgroup; exploration falls over the run, so every iteration differs.
pe::QlSchedule schedule() {
    pe::QlSchedule s;
    s.characters = 11;
    s.iterations = 5;
    s.end_iteration = 5;
    s.steps = 4;
    s.epsilon_first = 0.4f;
    s.epsilon_last = 0.05f;
    s.seed = 0x5e55ull;
    s.keep_q_tables = true;
    return s;
}

std::uint64_t problem_bytes(const pe::QlProblem& p) {
    return 4 * (p.start.size() + p.original.size() + p.action_values.size() + p.action_counts.size());
}

TEST(QlSession, SteppedOneIterationAtATimeEqualsOneCallOnBothBackends) {
    const pe::QlProblem p = problem();
    for (auto& backend : both_backends()) {
        SCOPED_TRACE(backend->name());
        const pe::QlLearned whole = backend->learn_ql(p, schedule());
        const std::unique_ptr<pe::QlSession> session = backend->start_ql(p, schedule());
        EXPECT_EQ(session->traffic().uploaded_bytes, problem_bytes(p));
        for (std::uint32_t end = 1; end <= 5; ++end) {
            session->advance(end);
            EXPECT_EQ(session->iterations_done(), end);
            EXPECT_EQ(session->traffic().downloaded_bytes, 0u) << "after iteration " << end;
        }
        EXPECT_EQ(session->traffic().uploaded_bytes, problem_bytes(p));
        EXPECT_EQ(session->learner_errors(0), whole.learner_errors);
        EXPECT_EQ(session->policies(), whole.policies);
        EXPECT_EQ(session->q_tables(), whole.q_tables);
        EXPECT_NE(*std::min_element(whole.q_tables.begin(), whole.q_tables.end()), 0.0f) << "the run learned nothing";
    }
}

// Reading mid-run (as a checkpoint does) leaves the run's course as it was.
TEST(QlSession, ReadsBetweenStepsLeaveTheRunAsItWasOnBothBackends) {
    const pe::QlProblem p = problem();
    for (auto& backend : both_backends()) {
        SCOPED_TRACE(backend->name());
        const pe::QlLearned whole = backend->learn_ql(p, schedule());
        const std::unique_ptr<pe::QlSession> session = backend->start_ql(p, schedule());
        const std::ptrdiff_t row = p.transforms * schedule().characters;   // the errors of one iteration
        session->advance(2);
        EXPECT_EQ(session->learner_errors(0),
                  std::vector<float>(whole.learner_errors.begin(), whole.learner_errors.begin() + 2 * row));
        session->q_tables();
        session->policies();
        session->advance(5);
        EXPECT_EQ(session->q_tables(), whole.q_tables);
        EXPECT_EQ(session->learner_errors(0), whole.learner_errors);
        // Only the rows asked for come down: a checkpoint reads the iterations since the last one.
        const std::uint64_t before = session->traffic().downloaded_bytes;
        EXPECT_EQ(session->learner_errors(2),
                  std::vector<float>(whole.learner_errors.begin() + 2 * row, whole.learner_errors.end()));
        EXPECT_EQ(session->traffic().downloaded_bytes - before, 3 * row * sizeof(float));
        EXPECT_EQ(session->learner_errors(4),
                  std::vector<float>(whole.learner_errors.begin() + 4 * row, whole.learner_errors.end()));
        EXPECT_EQ(session->traffic().q_table_reads, 2u);
    }
}

// Under the discrete-memory seam the tables live where the host cannot map them: the start tables of a resumed
// span go up and the tables come down through staging, and still equal the CPU backend's bit for bit.
TEST(QlSession, StagingResumedSteppedRunEqualsTheCpuBackend) {
    const pe::QlProblem p = problem();
    auto cpu = pe::make_cpu_backend(0);
    setenv("POPENGINE_VULKAN_DISCRETE_MEMORY", "1", 1);
    auto vulkan = pe::make_vulkan_backend(std::nullopt);
    unsetenv("POPENGINE_VULKAN_DISCRETE_MEMORY");
    const pe::QlLearned whole = cpu->learn_ql(p, schedule());
    pe::QlSchedule first_two = schedule();
    first_two.end_iteration = 2;
    const pe::QlLearned start = cpu->learn_ql(p, first_two);
    pe::QlSchedule rest = schedule();
    rest.first_iteration = 2;
    rest.start_q_tables = start.q_tables;
    const std::unique_ptr<pe::QlSession> session = vulkan->start_ql(p, rest);
    for (std::uint32_t end = 3; end <= 5; ++end) session->advance(end);
    EXPECT_EQ(session->q_tables(), whole.q_tables);
    EXPECT_EQ(session->policies(), whole.policies);
    EXPECT_EQ(session->learner_errors(2),
              std::vector<float>(whole.learner_errors.begin() + std::ptrdiff_t(start.learner_errors.size()),
                                 whole.learner_errors.end()));
    const std::ptrdiff_t row = p.transforms * schedule().characters;
    EXPECT_EQ(session->learner_errors(4), std::vector<float>(whole.learner_errors.end() - row, whole.learner_errors.end()));
}

TEST(QlSession, BadStepsAndEarlyReadsAreRefused) {
    auto cpu = pe::make_cpu_backend(0);
    pe::QlSchedule empty = schedule();
    empty.first_iteration = 3;
    empty.end_iteration = 3;
    EXPECT_THROW(cpu->start_ql(problem(), empty), std::invalid_argument);
    pe::QlSchedule past_the_run = schedule();
    past_the_run.end_iteration = 6;
    EXPECT_THROW(cpu->start_ql(problem(), past_the_run), std::invalid_argument);

    const std::unique_ptr<pe::QlSession> session = cpu->start_ql(problem(), schedule());
    EXPECT_THROW(session->policies(), std::logic_error);
    EXPECT_THROW(session->learner_errors(0), std::logic_error);
    EXPECT_THROW(session->advance(0), std::invalid_argument);
    EXPECT_THROW(session->advance(6), std::invalid_argument);
    session->advance(2);
    EXPECT_THROW(session->advance(2), std::invalid_argument);
    EXPECT_EQ(session->iterations_done(), 2u);
    EXPECT_THROW(session->learner_errors(2), std::invalid_argument);   // no row yet

    pe::QlSchedule resumed = schedule();
    resumed.first_iteration = 3;
    const std::unique_ptr<pe::QlSession> rest = cpu->start_ql(problem(), resumed);
    rest->advance(4);
    EXPECT_THROW(rest->learner_errors(2), std::invalid_argument);   // before the session's first iteration
    EXPECT_EQ(rest->learner_errors(3).size(), std::size_t(problem().transforms) * schedule().characters);
}

// ql::run's traffic, against what its promises allow: the problem up; the errors of every iteration and the
// policies down once; the tables only for each checkpoint and, with keep_q_tables, at the end.
TEST(QlSession, ARunReadsTheTablesOnlyForCheckpointsAndTheEndOnBothBackends) {
    const pe::motion::Reference walk = pe::ql::synthetic_walk(25);
    pe::ql::Config config;
    config.characters = 11;
    config.iterations = 6;
    config.steps = 3;
    const std::uint64_t learners = 11 * walk.transforms();
    const std::uint64_t errors_and_policies = learners * (config.iterations + walk.frames) * 4;
    const std::uint64_t problem_up = 4 * (walk.transforms() * (2 + walk.frames + config.rotation_actions));
    pe::test::TemporaryFolder folder("popengine_ql_session");
    for (auto& backend : both_backends()) {
        SCOPED_TRACE(backend->name());
        std::uint32_t reports = 0;
        const auto count = [&](std::uint32_t) { ++reports; };

        const pe::ql::Result shown = pe::ql::run(*backend, walk, config, count);
        EXPECT_EQ(reports, config.iterations);
        EXPECT_EQ(shown.traffic.q_table_reads, 0u);
        EXPECT_EQ(shown.traffic.downloaded_bytes, errors_and_policies);
        EXPECT_EQ(shown.traffic.uploaded_bytes, problem_up);

        pe::ql::Config kept = config;
        kept.keep_q_tables = true;

        // Checkpoints after iterations 2, 4 and 6, the last serving the end: each reads the tables and the
        // policies, and the errors of the iterations since the one before, so every error comes down once.
        const pe::ql::Result kept_run = pe::ql::run(*backend, walk, kept, count);
        EXPECT_EQ(kept_run.traffic.q_table_reads, 1u);
        const std::uint64_t tables_down = kept_run.traffic.downloaded_bytes - errors_and_policies;
        const std::uint64_t policies_down = learners * walk.frames * 4;
        pe::ql::Config checkpointed = kept;
        checkpointed.checkpoint_path = (folder.path() / "run.qlckpt").string();
        checkpointed.checkpoint_every = 2;
        const pe::ql::Result checkpointed_run = pe::ql::run(*backend, walk, checkpointed, count);
        EXPECT_EQ(checkpointed_run.traffic.q_table_reads, 3u);
        EXPECT_EQ(checkpointed_run.traffic.downloaded_bytes,
                  learners * config.iterations * 4 + 3 * (policies_down + tables_down));
    }
}

// QL's host-memory rule counts one run's memory together. With the Q tables kept on the CPU backend, the driver's
// results and the session's own tables each take about 0.35 of the machine's memory: each fits the rule (half of
// it) alone, not both, so the run is refused naming both before allocating either. Under a 3 GB address-space
// limit a rule that let them through is a failed allocation instead, with another message.
TEST(QlSession, TheHostMemoryRuleCountsTheResultsAndTheCpuTablesTogether) {
#if defined(__SANITIZE_ADDRESS__)
    GTEST_SKIP() << "AddressSanitizer neither throws std::bad_alloc nor runs under an address-space limit";
#endif
    const std::uint64_t physical = std::uint64_t(sysconf(_SC_PHYS_PAGES)) * std::uint64_t(sysconf(_SC_PAGE_SIZE));
    // `popengine ql`'s defaults: the bundled walk's 6 transformations and 25 frames, 40 actions, 20 iterations.
    const std::uint64_t transforms = 6, frames = 25, actions = 40, iterations = 20;
    // Learner errors, policies, Q tables and character errors; the session's tables, paths and learner errors.
    const std::uint64_t results = 4 * (transforms * (iterations + frames + frames * actions) + iterations);
    const std::uint64_t session = 4 * transforms * (frames * actions + frames + iterations);
    const std::uint64_t characters = physical * 35 / 100 / results;
    ASSERT_LT(characters * session, physical / 2);
    ASSERT_GT(characters * (results + session), physical / 2);

    pe::test::TemporaryFolder folder("popengine_ql_memory");
    const std::filesystem::path log = folder.path() / "log";
    const std::string command = "ulimit -v 3000000; " + std::string(POPENGINE_CLI) +
                                " ql --backend cpu --q-tables --characters " + std::to_string(characters) + " --out " +
                                (folder.path() / "ql").string() + " >" + log.string() + " 2>&1";
    const int status = std::system(command.c_str());
    std::ifstream in(log);
    const std::string output{std::istreambuf_iterator<char>(in), {}};
    ASSERT_TRUE(WIFEXITED(status)) << output;
    EXPECT_EQ(WEXITSTATUS(status), 3) << output;
    const std::string named = "ql: the Q tables of " + std::to_string(characters) + " characters and the " +
                              std::to_string(characters * results) + " bytes held for their results need " +
                              std::to_string(characters * (results + session)) + " bytes of host memory";
    EXPECT_NE(output.find(named), std::string::npos) << output;
    EXPECT_FALSE(std::filesystem::exists(folder.path() / "ql"));
}

}  // namespace
