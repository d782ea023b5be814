// Choosing a backend at run time, and what happens where Vulkan is missing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <limits>
#include <sstream>

#include "backend.hpp"
#include "errors.hpp"
#include "vulkan/context.hpp"

namespace {

// Points the loader at a library that does not exist, as on a machine without libvulkan1, for one test.
class NoVulkanLoader : public testing::Test {
protected:
    void SetUp() override { setenv("POPENGINE_VULKAN_LOADER", "/nonexistent/libvulkan.so.1", 1); }
    void TearDown() override { unsetenv("POPENGINE_VULKAN_LOADER"); }
};

TEST_F(NoVulkanLoader, VulkanBackendFailsWithAClearMessage) {
    try {
        pe::make_vulkan_backend(std::nullopt);
        FAIL() << "a Vulkan backend was made without a loader";
    } catch (const pe::vk::Error& error) {
        EXPECT_NE(std::string(error.what()).find("no Vulkan loader"), std::string::npos) << error.what();
    }
}

TEST_F(NoVulkanLoader, AutoFallsBackToTheCpuWithOneLine) {
    std::ostringstream notices;
    auto backend = pe::make_backend({pe::BackendChoice::automatic, std::nullopt, 0}, notices);
    EXPECT_EQ(backend->name(), "cpu");
    const std::string said = notices.str();
    EXPECT_NE(said.find("using the CPU backend"), std::string::npos);
    EXPECT_EQ(std::count(said.begin(), said.end(), '\n'), 1);
}

// `auto` takes Vulkan only where a device is a GPU; where every device is a CPU implementation (lavapipe), the
// CPU backend, with one line that names the device. The oracle is the loader's own device list.
TEST(BackendChoice, AutoPicksVulkanOnlyWhereAGpuExists) {
    const std::vector<pe::vk::DeviceInfo> devices = pe::vk::enumerate_devices();
    const bool gpu = std::any_of(devices.begin(), devices.end(), [](const pe::vk::DeviceInfo& d) {
        return d.usable() && d.type != VK_PHYSICAL_DEVICE_TYPE_CPU;
    });
    std::ostringstream notices;
    auto backend = pe::make_backend({pe::BackendChoice::automatic, std::nullopt, 0}, notices);
    const std::string said = notices.str();
    if (gpu) {
        EXPECT_EQ(backend->name(), "vulkan");
        EXPECT_TRUE(said.empty()) << said;
    } else {
        EXPECT_EQ(backend->name(), "cpu");
        EXPECT_NE(said.find("CPU implementation (" + devices.front().name), std::string::npos) << said;
        EXPECT_NE(said.find("using the CPU backend"), std::string::npos) << said;
        EXPECT_EQ(said.find("--backend"), std::string::npos) << "a library caller has no flags: " << said;
        EXPECT_EQ(std::count(said.begin(), said.end(), '\n'), 1) << said;
    }
}

TEST(BackendChoice, ExplicitVulkanSelectsACpuImplementationToo) {
    std::ostringstream notices;
    auto backend = pe::make_backend({pe::BackendChoice::vulkan, std::nullopt, 0}, notices);
    EXPECT_EQ(backend->name(), "vulkan");
    EXPECT_TRUE(notices.str().empty());
}

TEST(BackendChoice, ParsesNamesAndRejectsOthers) {
    EXPECT_EQ(pe::parse_backend_choice("cpu"), pe::BackendChoice::cpu);
    EXPECT_EQ(pe::parse_backend_choice("vulkan"), pe::BackendChoice::vulkan);
    EXPECT_EQ(pe::parse_backend_choice("auto"), pe::BackendChoice::automatic);
    EXPECT_THROW(pe::parse_backend_choice("cuda"), pe::InputError);
}

TEST(BackendChoice, ExplicitDeviceIndexOutOfRangeIsAClearError) {
    try {
        pe::make_vulkan_backend(99);
        FAIL() << "device 99 was accepted";
    } catch (const pe::vk::Error& error) {
        EXPECT_NE(std::string(error.what()).find("device index 99"), std::string::npos) << error.what();
    }
}

// The Vulkan backend's limits are its device's, as the device list reports them; the CPU's bound only memory.
TEST(BackendLimits, VulkanReportsItsDevicesLimitsAndTheCpuOnlyMemory) {
    auto vulkan = pe::make_vulkan_backend(std::nullopt);
    const std::vector<pe::vk::DeviceInfo> devices = pe::vk::enumerate_devices();
    const auto device = std::find_if(devices.begin(), devices.end(), [&](const pe::vk::DeviceInfo& d) {
        return vulkan->device_description().rfind(d.name + " (", 0) == 0;
    });
    ASSERT_NE(device, devices.end()) << vulkan->device_description();
    const pe::BackendLimits limits = vulkan->limits();
    EXPECT_EQ(limits.max_binding_bytes, device->max_storage_buffer_range);
    EXPECT_EQ(limits.max_workgroups, device->max_workgroup_count_x);
    EXPECT_EQ(limits.binding_alignment, device->min_storage_buffer_offset_alignment);
    EXPECT_EQ(limits.max_allocation_bytes, device->max_allocation_bytes);
    EXPECT_EQ(limits.memory_bytes, device->device_local_bytes);

    const pe::BackendLimits cpu = pe::make_cpu_backend(1)->limits();
    EXPECT_EQ(cpu.max_binding_bytes, std::numeric_limits<std::uint64_t>::max());
    EXPECT_EQ(cpu.max_workgroups, std::numeric_limits<std::uint32_t>::max());
    EXPECT_GT(cpu.memory_bytes, 0u);
}

TEST(Devices, LavapipeIsListedWithItsLimits) {
    std::vector<pe::vk::DeviceInfo> devices = pe::vk::enumerate_devices();
    ASSERT_FALSE(devices.empty());
    for (const auto& device : devices) {
        EXPECT_FALSE(device.name.empty());
        EXPECT_GT(device.max_storage_buffer_range, 0u);
        EXPECT_GT(device.max_workgroup_count_x, 0u);
    }
}

}  // namespace
