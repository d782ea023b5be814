// read_chromosomes where the genes are not host-visible (the discrete-memory seam, as on a discrete GPU): the
// chromosomes asked for are gathered on the device and only they are downloaded. The oracle is the genes
// written: every gene read must be the one written to that chromosome.
#include <gtest/gtest.h>

#include <cstdlib>

#include "backend.hpp"
#include "test_support.hpp"
#include "vulkan/context.hpp"

namespace {

class StagingReads : public testing::TestWithParam<bool> {
protected:
    void SetUp() override { setenv("POPENGINE_VULKAN_DISCRETE_MEMORY", "1", 1); }
    void TearDown() override {
        unsetenv("POPENGINE_VULKAN_DISCRETE_MEMORY");
        unsetenv("POPENGINE_CAP_BINDING_BYTES");
        unsetenv("POPENGINE_CAP_ALLOCATION_BYTES");
    }
};

// Out of order, a repeat, every population, first and last slots: more than the 64 migrants first provided for.
std::vector<std::pair<std::uint32_t, std::uint32_t>> chromosomes_to_read(const pe::BatchShape& shape) {
    std::vector<std::pair<std::uint32_t, std::uint32_t>> which = {{shape.populations - 1, shape.chromosomes - 1}, {0, 0}, {0, 0}};
    for (std::uint32_t p = 0; p < shape.populations; ++p)
        for (std::uint32_t c = p % 3; c < shape.chromosomes; c += 3) which.push_back({p, c});
    return which;
}

TEST_P(StagingReads, ReadChromosomesReturnsTheGenesWritten) {
    const pe::BatchShape shape{5, 40, 24};
    if (GetParam()) {
        // Two populations to a binding, three to a buffer: the reads gather from several buffers.
        const pe::TileLayout layout = pe::TileLayout::of(shape);
        const std::uint64_t population_bytes = std::uint64_t(layout.tiles_per_population) * layout.tile_floats() * 4;
        setenv("POPENGINE_CAP_BINDING_BYTES", std::to_string(2 * population_bytes).c_str(), 1);
        setenv("POPENGINE_CAP_ALLOCATION_BYTES", std::to_string(3 * population_bytes).c_str(), 1);
    }
    auto backend = pe::make_vulkan_backend(std::nullopt);
    auto batch = backend->create_batch(shape, pe::test::random_targets(shape.populations, shape.genes, 6, 1, 3));
    const std::vector<float> written = pe::test::random_genes(shape, 29);
    backend->write_genes(*batch, written);
    const auto which = chromosomes_to_read(shape);
    ASSERT_GT(which.size(), 64u);
    const std::vector<float> read = backend->read_chromosomes(*batch, which);
    ASSERT_EQ(read.size(), which.size() * shape.genes);
    for (std::size_t i = 0; i < which.size(); ++i) {
        const auto [p, c] = which[i];
        for (std::uint32_t g = 0; g < shape.genes; ++g) {
            ASSERT_EQ(read[i * shape.genes + g], written[(std::size_t(p) * shape.chromosomes + c) * shape.genes + g])
                << "population " << p << ", chromosome " << c << ", gene " << g;
        }
    }
    EXPECT_TRUE(backend->read_chromosomes(*batch, {}).empty());
}

// The seam itself, which every "staging" test relies on: device buffers cannot be mapped, staging buffers can.
TEST_F(StagingReads, TheSeamHidesDeviceMemoryFromTheHost) {
    pe::vk::Context context;
    ASSERT_TRUE(context.simulates_discrete_memory());
    EXPECT_EQ(pe::vk::Buffer(context, 256, pe::vk::MemoryUse::device).mapped(), nullptr);
    EXPECT_NE(pe::vk::Buffer(context, 256, pe::vk::MemoryUse::upload).mapped(), nullptr);
    EXPECT_NE(pe::vk::Buffer(context, 256, pe::vk::MemoryUse::readback).mapped(), nullptr);
    unsetenv("POPENGINE_VULKAN_DISCRETE_MEMORY");
    EXPECT_FALSE(pe::vk::Context().simulates_discrete_memory());
}

// Host-visible memory under the seam behaves as non-coherent memory: a device copy sees the host's writes only
// after flush(), and the host sees the device's only after invalidate(), so a missing one fails.
TEST_F(StagingReads, HostWritesAndDeviceWritesCrossOnlyAtFlushAndInvalidate) {
    pe::vk::Context context;
    pe::vk::Buffer upload(context, 16, pe::vk::MemoryUse::upload);
    pe::vk::Buffer readback(context, 16, pe::vk::MemoryUse::readback);
    auto* source = static_cast<std::uint32_t*>(upload.mapped());
    auto* seen = static_cast<std::uint32_t*>(readback.mapped());
    auto copy_and_read = [&] {
        pe::vk::Sequence(context).copy(upload, 0, readback, 0, 16).run();
        return seen[0];
    };
    // New memory holds anything: zero the first words on both sides, through the path under test.
    source[0] = source[1] = 0;
    upload.flush();
    copy_and_read();
    readback.invalidate();
    ASSERT_EQ(seen[0], 0u);
    source[0] = 7;
    EXPECT_EQ(copy_and_read(), 0u) << "the device saw an unflushed host write, and the host an uninvalidated copy";
    readback.invalidate();
    EXPECT_EQ(seen[0], 0u) << "the device copied a host write that was never flushed";
    upload.flush();
    EXPECT_EQ(copy_and_read(), 0u) << "the host saw the device's write before invalidate()";
    readback.invalidate();
    EXPECT_EQ(seen[0], 7u);
    // Only the bytes the host changed reach the memory at flush: the device's write to word 1 of `upload`
    // survives the host's flush of word 0.
    pe::vk::Sequence(context).copy(readback, 0, upload, 4, 4).run();
    source[0] = 9;
    upload.flush();
    upload.invalidate();
    EXPECT_EQ(source[0], 9u);
    EXPECT_EQ(source[1], 7u);
}

INSTANTIATE_TEST_SUITE_P(Staging, StagingReads, testing::Values(false, true),
                         [](const testing::TestParamInfo<bool>& info) { return info.param ? "chunked" : "whole"; });

}  // namespace
