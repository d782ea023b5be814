// Philox4x32-10 against the Random123 known-answer vectors (kat_vectors), on the C++ kernel and on both backends;
// the pairs' gene stream, xoshiro128**, against its authors' reference code.
#include <gtest/gtest.h>

#include <sstream>

#include "backend.hpp"
#include "kernel_math.hpp"

namespace {

struct KnownAnswer {
    glm::uvec4 counter;
    glm::uvec2 key;
    glm::uvec4 expected;
};

const KnownAnswer kKnownAnswers[] = {
    {{0u, 0u, 0u, 0u}, {0u, 0u}, {0x6627e8d5u, 0xe169c58du, 0xbc57ac4cu, 0x9b00dbd8u}},
    {{0xffffffffu, 0xffffffffu, 0xffffffffu, 0xffffffffu}, {0xffffffffu, 0xffffffffu},
     {0x408f276du, 0x41c83b0eu, 0xa20bc7c6u, 0x6d5451fdu}},
    {{0x243f6a88u, 0x85a308d3u, 0x13198a2eu, 0x03707344u}, {0xa4093822u, 0x299f31d0u},
     {0xd16cfe09u, 0x94fdccebu, 0x5001e420u, 0x24126ea1u}},
};

TEST(Philox, MatchesRandom123KnownAnswers) {
    for (const KnownAnswer& answer : kKnownAnswers) {
        EXPECT_EQ(pe::kernel::philox4x32_10(answer.counter, answer.key), answer.expected);
    }
}

TEST(Philox, UnitFloatIsInHalfOpenRange) {
    EXPECT_EQ(pe::kernel::philox_unit_float(0u), 0.0f);
    EXPECT_LT(pe::kernel::philox_unit_float(0xffffffffu), 1.0f);
    EXPECT_EQ(pe::kernel::philox_symmetric(0u, 2.5f), -2.5f);
    EXPECT_LT(pe::kernel::philox_symmetric(0xffffffffu, 2.5f), 2.5f);
}

// The first words of xoshiro128** from state (1, 2, 3, 4), as prng.di.unimi.it/xoshiro128starstar.c computes
// them (result = rotl(s1 * 5, 7) * 9, then the state's xors, shift and rotation).
TEST(Xoshiro, MatchesTheReferenceImplementation) {
    pe::kernel::PhiloxBlock state = pe::kernel::philox_counter(1u, 2u, 3u, 4u);
    const std::uint32_t expected[] = {0x00002d00u, 0x00000000u, 0x005a7080u, 0x04389d80u, 0x79199d9bu, 0x61963b24u};
    for (const std::uint32_t word : expected) EXPECT_EQ(pe::kernel::xoshiro_next(state), word);
}

// Both backends must draw the same integers for the same (seed, counter), and the known answers.
void expect_backend_matches_kernel(pe::Backend& backend) {
    for (const KnownAnswer& answer : kKnownAnswers) {
        const std::uint64_t seed = (std::uint64_t(answer.key.y) << 32) | answer.key.x;
        std::vector<std::uint32_t> words =
            backend.philox_blocks(seed, {answer.counter.x, answer.counter.y, answer.counter.z, answer.counter.w}, 1);
        ASSERT_EQ(words.size(), 4u);
        for (int w = 0; w < 4; ++w) EXPECT_EQ(words[w], answer.expected[w]);
    }
    const std::uint64_t seed = 0x0123456789abcdefull;
    const std::array<std::uint32_t, 4> first = {0xfffffff0u, 7u, 11u, 13u};   // the first word wraps around
    const std::uint32_t blocks = 1000;                                          // not a multiple of the workgroup
    std::vector<std::uint32_t> words = backend.philox_blocks(seed, first, blocks);
    ASSERT_EQ(words.size(), blocks * 4u);
    for (std::uint32_t i = 0; i < blocks; ++i) {
        glm::uvec4 expected = pe::kernel::philox4x32_10({first[0] + i, first[1], first[2], first[3]},
                                                        {std::uint32_t(seed), std::uint32_t(seed >> 32)});
        for (int w = 0; w < 4; ++w) ASSERT_EQ(words[i * 4 + w], expected[w]) << "block " << i << " word " << w;
    }
}

TEST(Philox, CpuBackendMatchesKernel) {
    auto backend = pe::make_cpu_backend(0);
    expect_backend_matches_kernel(*backend);
}

TEST(Philox, VulkanBackendMatchesKernel) {
    auto backend = pe::make_vulkan_backend(std::nullopt);
    expect_backend_matches_kernel(*backend);
}

}  // namespace
