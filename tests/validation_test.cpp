// The validation plumbing itself: a deliberate misuse must be reported, or a clean suite would prove nothing.
#include <gtest/gtest.h>

#include "backends/shaders.hpp"
#include "test_support.hpp"
#include "vulkan/context.hpp"

namespace {

TEST(Validation, IsOnForTheTestSuite) { EXPECT_TRUE(pe::vk::validation_requested()); }

TEST(Validation, AMisalignedBindingIsReported) {
    pe::vk::Context context;
    ASSERT_TRUE(context.validation_enabled());
    pe::vk::Buffer words(context, 4096, pe::vk::MemoryUse::readback);
    const std::uint64_t before = pe::vk::validation_message_count();
    // Offset 4 breaks minStorageBufferOffsetAlignment (16 on lavapipe, at least 4 everywhere but never 4 there).
    ASSERT_GT(context.device_info().min_storage_buffer_offset_alignment, 4u);
    const pe::vk::BufferRange bindings[] = {{&words, 4, 1024}};
    const pe::shaders::PhiloxPush push{1, 2, 3, 4, 5, 6, 16};
    pe::vk::Sequence sequence(context);
    sequence.dispatch(context.pipeline(pe::shaders::philox_fill, {}), bindings, &push, 1);
    const std::uint64_t reported = pe::vk::validation_message_count() - before;
    EXPECT_GE(reported, 1u);
    pe::test::expected_validation_messages = reported;
}

}  // namespace
