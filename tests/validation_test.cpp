// The validation plumbing itself: a deliberate misuse must be reported, by its VUID, as a test failure unless the
// test expects it, or a clean suite would prove nothing.
#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include "backend.hpp"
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

// The minimum-limits profile (POPENGINE_VULKAN_MINIMUM_LIMITS=1): the backend sees the specification's required
// minimums (its "Required Limits" table), whatever the device offers beyond them; any value but 0 or 1 is refused.
TEST(LimitsProfile, TheBackendSeesTheSpecificationsMinimums) {
    setenv("POPENGINE_VULKAN_MINIMUM_LIMITS", "1", 1);
    const pe::BackendLimits limits = pe::make_vulkan_backend(std::nullopt)->limits();
    setenv("POPENGINE_VULKAN_MINIMUM_LIMITS", "yes", 1);
    EXPECT_THROW(pe::make_vulkan_backend(std::nullopt), pe::vk::Error);
    unsetenv("POPENGINE_VULKAN_MINIMUM_LIMITS");
    const pe::BackendLimits device = pe::make_vulkan_backend(std::nullopt)->limits();
    EXPECT_EQ(limits.max_binding_bytes, std::min<std::uint64_t>(device.max_binding_bytes, 1u << 27));
    EXPECT_EQ(limits.max_allocation_bytes, std::min<std::uint64_t>(device.max_allocation_bytes, 1u << 30));
    EXPECT_EQ(limits.max_workgroups, std::min<std::uint32_t>(device.max_workgroups, 65535));
    EXPECT_EQ(limits.binding_alignment, 256u);
}

}  // namespace
