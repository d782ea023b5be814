// The validation plumbing itself: a deliberate misuse must be reported, by its VUID, as a test failure unless the
// test expects it, or a clean suite would prove nothing.
#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include "backends/shaders.hpp"
#include "test_support.hpp"
#include "vulkan/context.hpp"

namespace {

// A storage buffer's offset must be a multiple of minStorageBufferOffsetAlignment (checked at
// vkCmdPushDescriptorSetKHR).
const char* const kMisalignedBinding = "VUID-VkWriteDescriptorSet-descriptorType-00328";

// Records one dispatch whose binding starts at offset 4, which breaks minStorageBufferOffsetAlignment (16 on
// lavapipe, at least 4 everywhere but never 4 there).
void dispatch_misaligned(pe::vk::Context& context) {
    pe::vk::Buffer words(context, 4096, pe::vk::MemoryUse::readback);
    ASSERT_GT(context.device_info().min_storage_buffer_offset_alignment, 4u);
    const pe::vk::BufferRange bindings[] = {{&words, 4, 1024}};
    const pe::shaders::PhiloxPush push{1, 2, 3, 4, 5, 6, 16};
    pe::vk::Sequence sequence(context);
    sequence.dispatch(context.pipeline(pe::shaders::philox_fill, {}), bindings, &push, 1);
}

TEST(Validation, IsOnForTheTestSuite) { EXPECT_TRUE(pe::vk::validation_requested()); }

TEST(Validation, AMisalignedBindingIsReportedByItsVuid) {
    pe::vk::Context context;
    ASSERT_TRUE(context.validation_enabled());
    pe::test::ExpectValidationMessage expected(kMisalignedBinding);
    dispatch_misaligned(context);
    EXPECT_EQ(expected.seen(), 1u);
}

TEST(Validation, AnUnexpectedMessageFailsTheTestWithItsText) {
    pe::vk::Context context;
    EXPECT_NONFATAL_FAILURE(dispatch_misaligned(context), kMisalignedBinding);
}

// The CLI's main returns this: a run that would succeed fails once the layer reported anything.
TEST(Validation, AMessageMakesASuccessfulExitStatusFail) {
    pe::vk::Context context;
    pe::test::ExpectValidationMessage expected(kMisalignedBinding);
    dispatch_misaligned(context);
    ASSERT_GT(pe::vk::validation_message_count(), 0u);
    EXPECT_EQ(pe::vk::exit_status_after_validation(0), 1);
    EXPECT_EQ(pe::vk::exit_status_after_validation(3), 3);
}

}  // namespace
