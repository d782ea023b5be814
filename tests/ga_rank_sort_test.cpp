// The rank keys' radix sort against std::sort, the oracle, on the key shapes the GA makes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>
#include <vector>

#include "ga/ranking.hpp"

namespace {

// A rank key as the engine makes one for a non-negative cost: the cost's bits with the top bit set, the slot below.
std::uint64_t key_of(float cost, std::uint32_t slot) {
    std::uint32_t bits;
    std::memcpy(&bits, &cost, sizeof(bits));
    return std::uint64_t(bits | 0x80000000u) << 32 | slot;
}

void expect_sorted_as_std_sort(std::vector<std::uint64_t> keys) {
    std::vector<std::uint64_t> expected = keys;
    std::sort(expected.begin(), expected.end());
    pe::ga::radix_sort(keys.data(), keys.data() + keys.size());
    EXPECT_EQ(keys, expected);
}

TEST(GaRankSort, CostsOfOneScaleWithTiesBrokenBySlot) {
    std::mt19937 random(7);
    std::uniform_real_distribution<float> cost(1.0f, 1.5f);   // one exponent: the top bytes are shared
    for (const std::uint32_t n : {0u, 1u, 1000u, 1023u, 1024u, 5000u, 100000u}) {
        std::vector<std::uint64_t> keys;
        float previous = 1.0f;
        for (std::uint32_t slot = 0; slot < n; ++slot) {
            // Every fourth cost repeats the one before, so the slot decides their order.
            const float c = slot % 4 == 3 ? previous : cost(random);
            keys.push_back(key_of(c, n - 1 - slot));
            previous = c;
        }
        expect_sorted_as_std_sort(keys);
    }
}

TEST(GaRankSort, CostsOverManyScalesAndEveryByteOfTheSlot) {
    std::mt19937_64 random(11);
    std::vector<std::uint64_t> keys(70000);
    for (std::uint64_t& key : keys) key = random();
    expect_sorted_as_std_sort(keys);
}

TEST(GaRankSort, KeysThatAllShareEveryByteButOne) {
    std::vector<std::uint64_t> keys;
    for (std::uint32_t i = 0; i < 4096; ++i) keys.push_back(0xC0000000'00000000ull | ((i * 37u) % 251u) << 8);
    expect_sorted_as_std_sort(keys);
}

TEST(GaRankSort, AByteAllButOneKeyShare) {
    std::vector<std::uint64_t> keys(4095, 0xBF800000'00000105ull);
    keys.push_back(0xBF800000'00000103ull);   // last in, first out
    expect_sorted_as_std_sort(keys);
}

}  // namespace
