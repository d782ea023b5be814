#include <gtest/gtest.h>

#include "errors.hpp"
#include "ga/pairing.hpp"

namespace {

using pe::ga::Pairing;

TEST(GaPairing, RankWeightsAreThePapersTable1) {
    const std::vector<double> weights = pe::ga::rank_weights(4);
    ASSERT_EQ(weights.size(), 4u);
    EXPECT_DOUBLE_EQ(weights[0], 0.4);
    EXPECT_DOUBLE_EQ(weights[1], 0.3);
    EXPECT_DOUBLE_EQ(weights[2], 0.2);
    EXPECT_DOUBLE_EQ(weights[3], 0.1);
}

TEST(GaPairing, CostWeightsMeasureFromTheBestDiscarded) {
    // Survivors cost 1, 2, 3; the best discarded 5: weights (4, 3, 2) / 9.
    const float kept[] = {1.0f, 2.0f, 3.0f};
    const std::vector<double> weights = pe::ga::cost_weights(kept, 5.0f);
    EXPECT_DOUBLE_EQ(weights[0], 4.0 / 9.0);
    EXPECT_DOUBLE_EQ(weights[2], 2.0 / 9.0);
    const float tied[] = {5.0f, 5.0f};
    EXPECT_EQ(pe::ga::cost_weights(tied, 5.0f), (std::vector<double>{0.5, 0.5}));
}

TEST(GaPairing, TopBottomPairsNeighboursInRankOrder) {
    const float kept[] = {1, 2, 3, 4, 5, 6};
    pe::ga::HostStream random(1, 0, 0, 0);
    auto pairs = pe::ga::choose_pairs(Pairing::top_bottom, kept, 7.0f, 3, 2, random);
    EXPECT_EQ(pairs, (std::vector<std::pair<std::uint32_t, std::uint32_t>>{{0, 1}, {2, 3}, {4, 5}}));
}

TEST(GaPairing, EveryStrategyPairsTwoDifferentSurvivors) {
    const float kept[] = {1, 2, 3, 4};
    for (Pairing pairing : {Pairing::top_bottom, Pairing::random, Pairing::rank_weighted, Pairing::cost_weighted,
                            Pairing::tournament}) {
        pe::ga::HostStream random(3, 0, 1, 2);
        for (auto [father, mother] : pe::ga::choose_pairs(pairing, kept, 5.0f, 500, 2, random)) {
            EXPECT_NE(father, mother) << pe::ga::to_string(pairing);
            EXPECT_LT(father, 4u);
            EXPECT_LT(mother, 4u);
        }
    }
}

TEST(GaPairing, RankWeightedFathersFollowTheWeights) {
    const float kept[] = {1, 2, 3, 4};
    pe::ga::HostStream random(11, 0, 0, 0);
    const std::uint32_t pairs = 20000;
    std::vector<int> fathers(4);
    for (auto [father, mother] : pe::ga::choose_pairs(Pairing::rank_weighted, kept, 5.0f, pairs, 2, random)) ++fathers[father];
    for (int n = 0; n < 4; ++n) EXPECT_NEAR(fathers[n] / double(pairs), 0.4 - 0.1 * n, 0.015) << "rank " << n + 1;
}

TEST(GaPairing, LargerTournamentsFavourTheBest) {
    std::vector<float> kept(100);
    for (int i = 0; i < 100; ++i) kept[i] = float(i);
    auto mean_father = [&](std::uint32_t size) {
        pe::ga::HostStream random(5, 0, 0, 0);
        double sum = 0;
        for (auto [father, mother] : pe::ga::choose_pairs(Pairing::tournament, kept, 100.0f, 5000, size, random)) sum += father;
        return sum / 5000;
    };
    EXPECT_NEAR(mean_father(1), 49.5, 2.5);   // size 1 is uniform
    EXPECT_LT(mean_father(4), 25.0);          // E[min of 4 uniform ranks] is about 19.6
}

TEST(GaPairing, NamesParseBackAndUnknownNamesAreRefused) {
    for (Pairing pairing : {Pairing::top_bottom, Pairing::random, Pairing::rank_weighted, Pairing::cost_weighted,
                            Pairing::tournament}) {
        EXPECT_EQ(pe::ga::parse_pairing(pe::ga::to_string(pairing)), pairing);
    }
    EXPECT_THROW(pe::ga::parse_pairing("roulette"), pe::InputError);
}

}  // namespace
