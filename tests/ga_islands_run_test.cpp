// Islands inside the GA run: the same results on both backends, and the same results whether a problem's
// islands share one process or are split over several (here two threads with an in-memory exchange standing in
// for MPI ranks).
#include <gtest/gtest.h>

#include <condition_variable>
#include <map>
#include <mutex>
#include <thread>

#include "errors.hpp"
#include "ga/ga.hpp"
#include "test_support.hpp"

namespace {

using pe::ga::MigrantPacket;

// Ranks of one process meeting at every migration step: each drops its packets, waits for every rank's, and
// takes what is addressed to it.
class Mailbox {
public:
    explicit Mailbox(std::uint32_t ranks) : ranks_(ranks) {}

    std::vector<MigrantPacket> exchange(std::uint32_t rank, std::uint32_t generation, std::uint32_t islands_per_rank,
                                        std::vector<MigrantPacket> outgoing) {
        std::unique_lock lock(mutex_);
        Step& step = steps_[generation];
        for (MigrantPacket& packet : outgoing) step.packets.push_back(std::move(packet));
        ++step.arrived;
        changed_.notify_all();
        changed_.wait(lock, [&] { return step.arrived == ranks_; });
        std::vector<MigrantPacket> mine;
        for (const MigrantPacket& packet : step.packets) {
            if (packet.to_island / islands_per_rank == rank) mine.push_back(packet);
        }
        std::sort(mine.begin(), mine.end(), [](const auto& a, const auto& b) {
            return std::tie(a.problem, a.to_island, a.from_island) < std::tie(b.problem, b.to_island, b.from_island);
        });
        return mine;
    }

private:
    struct Step {
        std::uint32_t arrived = 0;
        std::vector<MigrantPacket> packets;
    };
    std::uint32_t ranks_;
    std::mutex mutex_;
    std::condition_variable changed_;
    std::map<std::uint32_t, Step> steps_;
};

class MailboxExchange final : public pe::ga::MigrantExchange {
public:
    MailboxExchange(Mailbox& mailbox, std::uint32_t rank, std::uint32_t ranks) : mailbox_(mailbox), rank_(rank), ranks_(ranks) {}
    std::uint32_t rank() const override { return rank_; }
    std::uint32_t ranks() const override { return ranks_; }
    std::vector<MigrantPacket> exchange(std::uint32_t generation, std::uint32_t islands_per_rank,
                                        std::vector<MigrantPacket> outgoing, std::uint32_t expected) override {
        std::vector<MigrantPacket> incoming = mailbox_.exchange(rank_, generation, islands_per_rank, std::move(outgoing));
        EXPECT_EQ(incoming.size(), expected);
        return incoming;
    }

private:
    Mailbox& mailbox_;
    std::uint32_t rank_, ranks_;
};

pe::ga::Config island_config(pe::ga::Topology topology) {
    pe::ga::Config config;
    config.population = 20;
    config.settings = {{pe::ga::Pairing::random, pe::ga::Mating::blend}, {pe::ga::Pairing::tournament, pe::ga::Mating::uniform}};
    config.max_generations = 12;
    config.acceptable_cost = 0.0;
    config.islands.islands = 4;
    config.islands.topology = topology;
    config.islands.period = 3;
    config.islands.migrants = 2;
    config.seed = 77;
    return config;
}

TEST(GaIslandsRun, MigrantsMoveAndBothBackendsAgree) {
    const pe::motion::Reference reference = pe::test::walk_reference(4, 6);
    auto cpu = pe::make_cpu_backend(0);
    auto vulkan = pe::make_vulkan_backend(std::nullopt);
    const pe::ga::Config config = island_config(pe::ga::Topology::ring);
    const pe::ga::Result a = pe::ga::run(*cpu, reference, config);
    const pe::ga::Result b = pe::ga::run(*vulkan, reference, config);
    // 2 settings x 4 clusters x 4 islands, 2 migrants each, at generations 3, 6, 9, 12.
    EXPECT_EQ(a.migrants_moved, 2u * 4 * 4 * 2 * 4);
    EXPECT_EQ(b.migrants_moved, a.migrants_moved);
    pe::test::expect_ga_runs_agree(*vulkan, "ring of 4 islands", a, b);
}

TEST(GaIslandsRun, MigrationChangesTheRunAndNoTopologyIsIsolatedIslands) {
    const pe::motion::Reference reference = pe::test::walk_reference(4, 6);
    auto cpu = pe::make_cpu_backend(0);
    const pe::ga::Result ring = pe::ga::run(*cpu, reference, island_config(pe::ga::Topology::ring));
    const pe::ga::Result none = pe::ga::run(*cpu, reference, island_config(pe::ga::Topology::none));
    EXPECT_EQ(none.migrants_moved, 0u);
    bool differs = false;
    for (std::size_t p = 0; p < ring.populations.size(); ++p) {
        differs = differs || ring.populations[p].best_cost_curve != none.populations[p].best_cost_curve;
        // Until the first migration (generation 3) islands evolve alone: the same in both runs.
        for (std::size_t g = 0; g < 3; ++g) {
            EXPECT_EQ(ring.populations[p].best_cost_curve[g], none.populations[p].best_cost_curve[g]);
        }
    }
    EXPECT_TRUE(differs);
}

TEST(GaIslandsRun, SplittingIslandsOverRanksChangesNothing) {
    const pe::motion::Reference reference = pe::test::walk_reference(4, 6);
    for (pe::ga::Topology topology : {pe::ga::Topology::ring, pe::ga::Topology::fully_connected}) {
        SCOPED_TRACE(pe::ga::to_string(topology));
        const pe::ga::Config config = island_config(topology);
        auto single_backend = pe::make_cpu_backend(1);
        const pe::ga::Result single = pe::ga::run(*single_backend, reference, config);

        Mailbox mailbox(2);
        MailboxExchange exchanges[] = {{mailbox, 0, 2}, {mailbox, 1, 2}};
        pe::ga::Result split[2];
        std::thread ranks[2];
        for (std::uint32_t r = 0; r < 2; ++r) {
            ranks[r] = std::thread([&, r] {
                pe::ga::Config rank_config = config;
                rank_config.exchange = &exchanges[r];
                auto backend = pe::make_cpu_backend(1);
                split[r] = pe::ga::run(*backend, reference, rank_config);
            });
        }
        for (std::thread& rank : ranks) rank.join();
        EXPECT_GT(split[0].migrants_received, 0u);
        EXPECT_EQ(split[0].migrants_sent, split[1].migrants_received);
        // Population q * 4 + i of the single process is population q * 2 + i % 2 of rank i / 2.
        ASSERT_EQ(single.populations.size(), 2 * split[0].populations.size());
        for (std::size_t q = 0; q < single.populations.size() / 4; ++q) {
            for (std::size_t i = 0; i < 4; ++i) {
                EXPECT_EQ(single.populations[q * 4 + i].best_cost_curve,
                          split[i / 2].populations[q * 2 + i % 2].best_cost_curve) << "problem " << q << " island " << i;
            }
        }
    }
}

TEST(GaIslandsRun, RefusesIslandsThatDoNotDivideOverTheRanks) {
    const pe::motion::Reference reference = pe::test::walk_reference(4, 6);
    Mailbox mailbox(3);
    MailboxExchange exchange(mailbox, 0, 3);
    pe::ga::Config config = island_config(pe::ga::Topology::ring);
    config.exchange = &exchange;
    auto cpu = pe::make_cpu_backend(1);
    EXPECT_THROW(pe::ga::run(*cpu, reference, config), pe::InputError);
}

}  // namespace
