// MpiExchange in one process (a 1-rank MPI job): packets addressed to this rank come back sorted and bit for bit,
// and bad input is refused. tests/mpi_exchange_main.cpp checks 2-rank jobs under mpirun.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <vector>

#include "errors.hpp"
#include "mpi/mpi_exchange.hpp"

namespace {

using pe::ga::MigrantPacket;
using pe::mpi::MpiExchange;

// The process's first exchange starts MPI and finalises it at exit: MPI cannot start twice in one process, so
// every test shares it (others made alongside it find MPI running and leave it so).
MpiExchange& world() {
    static MpiExchange exchange;
    return exchange;
}

MigrantPacket packet(std::uint32_t problem, std::uint32_t from, std::uint32_t to, float value) {
    return {problem, from, to, {value, -0.0f, std::numeric_limits<float>::denorm_min(), -value}, {value / 7.0f, value}};
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

TEST(MpiExchange, OneProcessIsRankZeroOfOne) {
    EXPECT_EQ(world().rank(), 0u);
    EXPECT_EQ(world().ranks(), 1u);
    EXPECT_EQ(world().timeout(), MpiExchange::default_timeout);
}

TEST(MpiExchange, PacketsToThisRankComeBackSortedAndExact) {
    for (std::uint32_t generation = 0; generation < 40; generation += 10) {
        // Islands 0..3 all live on rank 0; sent out of order.
        const std::vector<MigrantPacket> sent = {
            packet(1, 2, 0, 1.5f), packet(0, 3, 1, 2.5f), packet(1, 1, 0, 3.5f),
            packet(0, 0, 1, 4.5f), packet(0, 2, 0, 5.5f + float(generation)),
        };
        const std::vector<MigrantPacket> got = world().exchange(generation, 4, sent, 5);
        // (problem, to_island, from_island)
        const std::vector<std::size_t> order = {4, 3, 1, 2, 0};
        ASSERT_EQ(got.size(), order.size());
        for (std::size_t i = 0; i < order.size(); ++i) {
            const MigrantPacket& want = sent[order[i]];
            EXPECT_EQ(got[i].problem, want.problem);
            EXPECT_EQ(got[i].from_island, want.from_island);
            EXPECT_EQ(got[i].to_island, want.to_island);
            EXPECT_TRUE(same_bits(got[i].genes, want.genes)) << "packet " << i;
            EXPECT_TRUE(same_bits(got[i].costs, want.costs)) << "packet " << i;
        }
    }
}

TEST(MpiExchange, AStepWithoutMigrantsReturnsNone) {
    EXPECT_TRUE(world().exchange(5, 2, {}, 0).empty());
}

TEST(MpiExchange, AWrongExpectedCountIsAnError) {
    try {
        world().exchange(7, 2, {packet(0, 1, 0, 1.0f)}, 2);
        FAIL() << "no error";
    } catch (const std::runtime_error& error) {
        EXPECT_NE(std::string(error.what()).find("expected 2 migrant packets at generation 7, received 1"),
                  std::string::npos) << error.what();
    }
    // The exchange is still usable: every message of that step arrived.
    EXPECT_EQ(world().exchange(8, 2, {packet(0, 1, 0, 1.0f)}, 1).size(), 1u);
}

TEST(MpiExchange, AnIslandBeyondTheRanksIsAnInputError) {
    EXPECT_THROW(world().exchange(0, 2, {packet(0, 0, 2, 1.0f)}, 0), pe::InputError);   // island 2: rank 1
    EXPECT_THROW(world().exchange(0, 0, {}, 0), pe::InputError);
}

TEST(MpiExchange, TheEnvironmentOverridesTheTimeout) {
    world();
    ASSERT_EQ(setenv("POPENGINE_MPI_TIMEOUT_S", "1.5", 1), 0);
    EXPECT_EQ(MpiExchange(std::chrono::seconds(9)).timeout(), std::chrono::duration<double>(1.5));
    for (const char* bad : {"abc", "0", "-3", "2s", ""}) {
        ASSERT_EQ(setenv("POPENGINE_MPI_TIMEOUT_S", bad, 1), 0);
        EXPECT_THROW(MpiExchange{}, pe::InputError) << "'" << bad << "'";
    }
    ASSERT_EQ(unsetenv("POPENGINE_MPI_TIMEOUT_S"), 0);
    EXPECT_EQ(MpiExchange(std::chrono::seconds(9)).timeout(), std::chrono::seconds(9));
}

}  // namespace
