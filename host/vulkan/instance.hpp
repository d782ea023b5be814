// What the units of the Vulkan core share and callers of context.hpp need not see: turning a VkResult into an
// Error, and the loader, instance and physical-device steps a Context is made from (instance.cpp).
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "context.hpp"

namespace pe::vk {

std::string result_name(VkResult result);
// Throws an Error naming `call` unless `result` is VK_SUCCESS.
void check(VkResult result, const char* call);

// Opens the loader (POPENGINE_VULKAN_LOADER, else libvulkan.so.1) and loads the functions that need no instance.
void load_global(Functions& fn);
void load_device(Functions& fn, VkDevice device);
// With the Khronos validation layer and a messenger that counts its messages where `validation` is set.
VkInstance create_instance(Functions& fn, bool validation, VkDebugUtilsMessengerEXT* messenger);
std::vector<VkPhysicalDevice> physical_devices(const Functions& fn, VkInstance instance);
std::optional<std::uint32_t> compute_queue_family(const Functions& fn, VkPhysicalDevice device);
DeviceInfo describe(const Functions& fn, VkPhysicalDevice device, std::uint32_t index);
// The preference among usable devices: discrete > integrated > virtual > CPU > other.
int type_rank(VkPhysicalDeviceType type);

}  // namespace pe::vk
