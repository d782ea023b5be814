#include <gtest/gtest.h>

#include <set>

#include "errors.hpp"
#include "ga/islands.hpp"

namespace {

using pe::ga::IslandConfig;
using pe::ga::Replacement;
using pe::ga::Topology;

// Island i's order: slots i*10 .. i*10+9 are not real slots, just distinct labels per island.
struct Islands {
    explicit Islands(std::uint32_t count, std::uint32_t n = 10) {
        for (std::uint32_t i = 0; i < count; ++i) {
            std::vector<std::uint32_t> order(n);
            for (std::uint32_t c = 0; c < n; ++c) order[c] = n - 1 - c;   // best first: slot 9, 8, ...
            orders.push_back(order);
        }
        for (std::uint32_t i = 0; i < count; ++i) views.push_back({100 + i, orders[i], 100 + i});
    }
    std::vector<std::vector<std::uint32_t>> orders;
    std::vector<pe::ga::IslandView> views;
};

TEST(GaIslands, RingSendsTheBestToTheNextIslandsWorst) {
    Islands islands(3);
    IslandConfig config;
    config.islands = 3;
    config.migrants = 2;
    const auto moves = pe::ga::plan_migrations(config, islands.views, 1, 10);
    ASSERT_EQ(moves.size(), 6u);
    for (const pe::Migration& m : moves) {
        EXPECT_EQ(m.to_population, 100 + (m.from_population - 100 + 1) % 3) << "ring successor";
        EXPECT_TRUE(m.from_chromosome == 9 || m.from_chromosome == 8) << "one of the sender's best two";
        EXPECT_TRUE(m.to_chromosome == 0 || m.to_chromosome == 1) << "one of the receiver's worst two";
    }
}

TEST(GaIslands, FullyConnectedReachesEveryOtherIslandOnce) {
    Islands islands(4);
    IslandConfig config;
    config.islands = 4;
    config.topology = Topology::fully_connected;
    const auto moves = pe::ga::plan_migrations(config, islands.views, 1, 10);
    EXPECT_EQ(moves.size(), 12u);
    std::set<std::pair<std::uint32_t, std::uint32_t>> links;
    std::set<std::pair<std::uint32_t, std::uint32_t>> destinations;
    for (const pe::Migration& m : moves) {
        EXPECT_NE(m.from_population, m.to_population);
        links.insert({m.from_population, m.to_population});
        destinations.insert({m.to_population, m.to_chromosome});
    }
    EXPECT_EQ(links.size(), 12u);
    EXPECT_EQ(destinations.size(), 12u) << "no slot receives two migrants";
}

TEST(GaIslands, RandomReplacementSparesTheReceiversBestAndIsReproducible) {
    Islands islands(2, 40);
    IslandConfig config;
    config.islands = 2;
    config.migrants = 5;
    config.replacement = Replacement::random;
    const auto moves = pe::ga::plan_migrations(config, islands.views, 7, 20);
    std::set<std::uint32_t> places;
    for (const pe::Migration& m : moves) {
        EXPECT_LT(m.to_chromosome, 35u) << "never one of the receiver's best 5 (slots 39..35)";
        places.insert(m.to_chromosome + 100 * m.to_population);
    }
    EXPECT_EQ(places.size(), moves.size());
    const auto again = pe::ga::plan_migrations(config, islands.views, 7, 20);
    for (std::size_t i = 0; i < moves.size(); ++i) EXPECT_EQ(moves[i].to_chromosome, again[i].to_chromosome);
}

TEST(GaIslands, NoTopologyOrOneIslandMovesNothing) {
    Islands islands(3);
    IslandConfig config;
    config.islands = 3;
    config.topology = Topology::none;
    EXPECT_TRUE(pe::ga::plan_migrations(config, islands.views, 1, 1).empty());
    config.topology = Topology::ring;
    config.islands = 1;
    EXPECT_TRUE(pe::ga::plan_migrations(config, std::span(islands.views).first(1), 1, 1).empty());
}

TEST(GaIslands, RefusesImpossibleSettings) {
    IslandConfig config;
    config.islands = 4;
    config.period = 0;
    EXPECT_THROW(config.validate(20), pe::InputError);
    config.period = 5;
    config.migrants = 11;   // more than half of 20
    EXPECT_THROW(config.validate(20), pe::InputError);
    config.migrants = 4;
    config.topology = Topology::fully_connected;   // 3 neighbours x 4 = 12 > 10
    EXPECT_THROW(config.validate(20), pe::InputError);
    config.migrants = 3;
    EXPECT_NO_THROW(config.validate(20));
    EXPECT_THROW(pe::ga::parse_topology("star"), pe::InputError);
    EXPECT_THROW(pe::ga::parse_replacement("oldest"), pe::InputError);
}

}  // namespace

namespace {

// Two processes holding islands 0-1 and 2-3 of a ring of 4: each side plans its half of the links, and together
// they make exactly the single-process plan.
TEST(GaIslands, SplitAcrossProcessesTheSidesOfEveryLinkMatch) {
    Islands all(4);
    IslandConfig config;
    config.islands = 4;
    config.migrants = 2;
    for (Topology topology : {Topology::ring, Topology::fully_connected}) {
        config.topology = topology;
        const auto single = pe::ga::plan_migrations(config, all.views, 3, 30);
        const auto first = pe::ga::plan_island_step(config, std::span(all.views).first(2), 0, 4, 3, 30);
        const auto second = pe::ga::plan_island_step(config, std::span(all.views).last(2), 2, 4, 3, 30);
        std::size_t crossing = 0;
        for (const auto* side : {&first, &second}) {
            const auto* other = side == &first ? &second : &first;
            // Every arrival here is announced as outgoing there, and vice versa.
            for (const auto& arrival : side->arrivals) {
                EXPECT_NE(std::find(other->outgoing.begin(), other->outgoing.end(),
                                    std::make_pair(arrival.from_island, arrival.to_island)),
                          other->outgoing.end());
                EXPECT_EQ(arrival.chromosomes.size(), 2u);
            }
            EXPECT_EQ(side->arrivals.size(), other->outgoing.size());
            crossing += side->arrivals.size() * 2;
        }
        EXPECT_EQ(first.local.size() + second.local.size() + crossing, single.size()) << pe::ga::to_string(topology);
    }
}

}  // namespace
