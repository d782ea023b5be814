// QL sessions (host/backend_ql.hpp): a run stepped one iteration at a time through a session equals one
// learn_ql call bit for bit on each backend, and nothing crosses to the host between steps; ql::run reads the Q
// tables only for checkpoints and, where kept, at the end, never per iteration; bad steps are refused.
#include <gtest/gtest.h>

#include <stdlib.h>

#include <algorithm>
#include <random>
#include <stdexcept>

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
        EXPECT_EQ(session->learner_errors(), whole.learner_errors);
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
        session->advance(2);
        const std::vector<float> first_two = session->learner_errors();
        EXPECT_EQ(first_two, std::vector<float>(whole.learner_errors.begin(),
                                                whole.learner_errors.begin() + std::ptrdiff_t(first_two.size())));
        EXPECT_EQ(first_two.size(), 2u * p.transforms * schedule().characters);
        session->q_tables();
        session->policies();
        session->advance(5);
        EXPECT_EQ(session->q_tables(), whole.q_tables);
        EXPECT_EQ(session->learner_errors(), whole.learner_errors);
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
    EXPECT_EQ(session->learner_errors(),
              std::vector<float>(whole.learner_errors.begin() + std::ptrdiff_t(start.learner_errors.size()),
                                 whole.learner_errors.end()));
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
    EXPECT_THROW(session->learner_errors(), std::logic_error);
    EXPECT_THROW(session->advance(0), std::invalid_argument);
    EXPECT_THROW(session->advance(6), std::invalid_argument);
    session->advance(2);
    EXPECT_THROW(session->advance(2), std::invalid_argument);
    EXPECT_EQ(session->iterations_done(), 2u);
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
        EXPECT_EQ(pe::ql::run(*backend, walk, kept, count).traffic.q_table_reads, 1u);

        // Checkpoints after iterations 2, 4 and 6, the last serving the end.
        pe::ql::Config checkpointed = kept;
        checkpointed.checkpoint_path = (folder.path() / "run.qlckpt").string();
        checkpointed.checkpoint_every = 2;
        EXPECT_EQ(pe::ql::run(*backend, walk, checkpointed, count).traffic.q_table_reads, 3u);
    }
}

}  // namespace
