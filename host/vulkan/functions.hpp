// The Vulkan entry points popengine calls, loaded at run time from the loader library. Linking the loader
// instead would stop the binary from starting on a machine without one, where the CPU backend must still run.
#pragma once
#include <vulkan/vulkan.h>

#define POPENGINE_VK_GLOBAL_FUNCTIONS(X) \
    X(vkCreateInstance)                  \
    X(vkEnumerateInstanceLayerProperties) \
    X(vkEnumerateInstanceExtensionProperties)

#define POPENGINE_VK_INSTANCE_FUNCTIONS(X)     \
    X(vkDestroyInstance)                       \
    X(vkEnumeratePhysicalDevices)              \
    X(vkGetPhysicalDeviceProperties)           \
    X(vkGetPhysicalDeviceProperties2)          \
    X(vkGetPhysicalDeviceFeatures2)            \
    X(vkGetPhysicalDeviceMemoryProperties)     \
    X(vkGetPhysicalDeviceQueueFamilyProperties) \
    X(vkEnumerateDeviceExtensionProperties)    \
    X(vkCreateDevice)                          \
    X(vkGetDeviceProcAddr)

#define POPENGINE_VK_DEBUG_FUNCTIONS(X) \
    X(vkCreateDebugUtilsMessengerEXT)   \
    X(vkDestroyDebugUtilsMessengerEXT)

#define POPENGINE_VK_DEVICE_FUNCTIONS(X) \
    X(vkDestroyDevice)                   \
    X(vkGetDeviceQueue)                  \
    X(vkDeviceWaitIdle)                  \
    X(vkCreateBuffer)                    \
    X(vkDestroyBuffer)                   \
    X(vkGetBufferMemoryRequirements)     \
    X(vkAllocateMemory)                  \
    X(vkFreeMemory)                      \
    X(vkBindBufferMemory)                \
    X(vkGetBufferDeviceAddress)          \
    X(vkMapMemory)                       \
    X(vkUnmapMemory)                     \
    X(vkFlushMappedMemoryRanges)         \
    X(vkInvalidateMappedMemoryRanges)    \
    X(vkCreatePipelineCache)             \
    X(vkDestroyPipelineCache)            \
    X(vkGetPipelineCacheData)            \
    X(vkCreateShaderModule)              \
    X(vkDestroyShaderModule)             \
    X(vkCreateDescriptorSetLayout)       \
    X(vkDestroyDescriptorSetLayout)      \
    X(vkCreatePipelineLayout)            \
    X(vkDestroyPipelineLayout)           \
    X(vkCreateComputePipelines)          \
    X(vkDestroyPipeline)                 \
    X(vkCreateCommandPool)               \
    X(vkDestroyCommandPool)              \
    X(vkAllocateCommandBuffers)          \
    X(vkFreeCommandBuffers)              \
    X(vkBeginCommandBuffer)              \
    X(vkEndCommandBuffer)                \
    X(vkCmdBindPipeline)                 \
    X(vkCmdPushConstants)                \
    X(vkCmdPushDescriptorSetKHR)         \
    X(vkCmdDispatch)                     \
    X(vkCmdDispatchIndirect)             \
    X(vkCmdPipelineBarrier)              \
    X(vkCmdCopyBuffer)                   \
    X(vkCmdWriteTimestamp)               \
    X(vkCmdResetQueryPool)               \
    X(vkCreateQueryPool)                 \
    X(vkDestroyQueryPool)                \
    X(vkGetQueryPoolResults)             \
    X(vkQueueSubmit)                     \
    X(vkCreateFence)                     \
    X(vkDestroyFence)                    \
    X(vkWaitForFences)                   \
    X(vkResetFences)

namespace pe::vk {

#define POPENGINE_VK_MEMBER(name) PFN_##name name = nullptr;
struct Functions {
    PFN_vkGetInstanceProcAddr vkGetInstanceProcAddr = nullptr;
    POPENGINE_VK_GLOBAL_FUNCTIONS(POPENGINE_VK_MEMBER)
    POPENGINE_VK_INSTANCE_FUNCTIONS(POPENGINE_VK_MEMBER)
    POPENGINE_VK_DEBUG_FUNCTIONS(POPENGINE_VK_MEMBER)
    POPENGINE_VK_DEVICE_FUNCTIONS(POPENGINE_VK_MEMBER)
};
#undef POPENGINE_VK_MEMBER

}  // namespace pe::vk
