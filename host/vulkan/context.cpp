// The Context: one device and its compute queue, the memory types each use of a buffer gets, and the pipelines
// built (through the pipeline cache on disk) once per shader and specialization.
#include <cstdlib>
#include <cstring>
#include <utility>

#include "instance.hpp"

namespace pe::vk {
namespace {

// Test seam: lavapipe's queue has timestamps, so the host-timer fallback of a queue family without them never
// runs there. POPENGINE_VULKAN_NO_TIMESTAMPS=1 makes the Context treat its queue as having none.
bool no_timestamps_requested() {
    const char* value = std::getenv("POPENGINE_VULKAN_NO_TIMESTAMPS");
    return value && *value && std::strcmp(value, "0") != 0;
}

}  // namespace

Context::Context(Options options)
    : validation_(options.validation), simulate_discrete_memory_(discrete_memory_requested()) {
    load_global(fn_);
    instance_ = create_instance(fn_, validation_, &messenger_);
    try {
        std::vector<VkPhysicalDevice> devices = physical_devices(fn_, instance_);
        if (devices.empty()) throw Error("Vulkan: the loader found no Vulkan device", VK_ERROR_INITIALIZATION_FAILED);
        std::optional<std::uint32_t> chosen;
        if (options.device_index) {
            if (*options.device_index >= devices.size()) {
                throw Error("Vulkan: device index " + std::to_string(*options.device_index) + " requested but only " +
                            std::to_string(devices.size()) + " device(s) exist (see `popengine devices`)");
            }
            const DeviceInfo requested = describe(fn_, devices[*options.device_index], *options.device_index);
            if (!requested.usable()) {
                throw Error("Vulkan: device " + std::to_string(*options.device_index) + " lacks " + requested.missing());
            }
            chosen = options.device_index;
        } else {
            int best_rank = -1;
            for (std::uint32_t i = 0; i < devices.size(); ++i) {
                DeviceInfo candidate = describe(fn_, devices[i], i);
                if (candidate.usable() && type_rank(candidate.type) > best_rank) {
                    best_rank = type_rank(candidate.type);
                    chosen = i;
                }
            }
            if (!chosen) {
                throw Error("Vulkan: no device has a compute queue, VK_KHR_push_descriptor and bufferDeviceAddress");
            }
        }
        physical_ = devices[*chosen];
        info_ = describe(fn_, physical_, *chosen);
        if (no_timestamps_requested()) info_.timestamps = false;
        queue_family_ = *compute_queue_family(fn_, physical_);
        fn_.vkGetPhysicalDeviceMemoryProperties(physical_, &memory_);

        const float priority = 1.0f;
        VkDeviceQueueCreateInfo queue_info{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
        queue_info.queueFamilyIndex = queue_family_;
        queue_info.queueCount = 1;
        queue_info.pQueuePriorities = &priority;
        const char* extensions[] = {VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME};
        VkPhysicalDeviceBufferDeviceAddressFeatures address{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_BUFFER_DEVICE_ADDRESS_FEATURES};
        address.bufferDeviceAddress = VK_TRUE;
        VkDeviceCreateInfo device_info{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
        device_info.pNext = &address;
        device_info.queueCreateInfoCount = 1;
        device_info.pQueueCreateInfos = &queue_info;
        device_info.enabledExtensionCount = 1;
        device_info.ppEnabledExtensionNames = extensions;
        check(fn_.vkCreateDevice(physical_, &device_info, nullptr, &device_), "vkCreateDevice");
        load_device(fn_, device_);
        fn_.vkGetDeviceQueue(device_, queue_family_, 0, &queue_);

        VkCommandPoolCreateInfo pool_info{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
        pool_info.queueFamilyIndex = queue_family_;
        check(fn_.vkCreateCommandPool(device_, &pool_info, nullptr, &command_pool_), "vkCreateCommandPool");
        pipeline_cache_ = std::make_unique<PipelineCache>(fn_, device_, info_.pipeline_cache_key);
    } catch (...) {
        destroy();
        throw;
    }
}

Context::~Context() { destroy(); }

void Context::destroy() {
    if (device_) {
        fn_.vkDeviceWaitIdle(device_);
        if (pipeline_cache_ && !pipelines_.empty()) pipeline_cache_->save();
        pipeline_cache_.reset();
        for (auto& [key, p] : pipelines_) {
            fn_.vkDestroyPipeline(device_, p.pipeline, nullptr);
            fn_.vkDestroyPipelineLayout(device_, p.layout, nullptr);
            fn_.vkDestroyDescriptorSetLayout(device_, p.set_layout, nullptr);
        }
        pipelines_.clear();
        if (command_pool_) fn_.vkDestroyCommandPool(device_, command_pool_, nullptr);
        fn_.vkDestroyDevice(device_, nullptr);
        device_ = VK_NULL_HANDLE;
    }
    if (instance_) {
        if (messenger_) fn_.vkDestroyDebugUtilsMessengerEXT(instance_, messenger_, nullptr);
        fn_.vkDestroyInstance(instance_, nullptr);
        instance_ = VK_NULL_HANDLE;
    }
}

std::uint32_t Context::memory_type_for(std::uint32_t allowed_types, MemoryUse use) const {
    VkMemoryPropertyFlags required = 0;
    VkMemoryPropertyFlags preferred = 0;
    switch (use) {
        case MemoryUse::device: preferred = VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT; break;
        case MemoryUse::upload:
            required = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
            preferred = VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT;
            break;
        case MemoryUse::readback:
            required = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
            preferred = VK_MEMORY_PROPERTY_HOST_CACHED_BIT;
            break;
    }
    std::optional<std::uint32_t> fallback;
    for (std::uint32_t t = 0; t < memory_.memoryTypeCount; ++t) {
        if (!(allowed_types & (1u << t))) continue;
        VkMemoryPropertyFlags flags = memory_.memoryTypes[t].propertyFlags;
        if ((flags & required) != required) continue;
        if ((flags & preferred) == preferred) return t;
        if (!fallback) fallback = t;
    }
    if (!fallback) throw Error("Vulkan: no memory type fits this buffer's use");
    return *fallback;
}

VkMemoryPropertyFlags Context::memory_flags_for(std::uint32_t type, MemoryUse use) const {
    VkMemoryPropertyFlags flags = memory_.memoryTypes[type].propertyFlags;
    if (!simulate_discrete_memory_) return flags;
    if (use == MemoryUse::device) return flags & ~(VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT);
    return flags & ~VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
}

const Pipeline& Context::pipeline(const Shader& shader, const std::vector<std::uint32_t>& specialization) {
    auto key = std::make_pair(&shader, specialization);
    if (auto found = pipelines_.find(key); found != pipelines_.end()) return found->second;

    Pipeline p;
    p.shader = &shader;
    std::vector<VkDescriptorSetLayoutBinding> bindings(shader.storage_buffers);
    for (std::uint32_t b = 0; b < shader.storage_buffers; ++b) {
        bindings[b] = {b, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
    }
    VkDescriptorSetLayoutCreateInfo set_info{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
    set_info.flags = VK_DESCRIPTOR_SET_LAYOUT_CREATE_PUSH_DESCRIPTOR_BIT_KHR;
    set_info.bindingCount = shader.storage_buffers;
    set_info.pBindings = bindings.data();
    check(fn_.vkCreateDescriptorSetLayout(device_, &set_info, nullptr, &p.set_layout), "vkCreateDescriptorSetLayout");

    VkPushConstantRange push{VK_SHADER_STAGE_COMPUTE_BIT, 0, shader.push_constant_bytes};
    VkPipelineLayoutCreateInfo layout_info{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
    layout_info.setLayoutCount = 1;
    layout_info.pSetLayouts = &p.set_layout;
    layout_info.pushConstantRangeCount = shader.push_constant_bytes ? 1 : 0;
    layout_info.pPushConstantRanges = &push;
    VkResult result = fn_.vkCreatePipelineLayout(device_, &layout_info, nullptr, &p.layout);
    if (result != VK_SUCCESS) {
        fn_.vkDestroyDescriptorSetLayout(device_, p.set_layout, nullptr);
        check(result, "vkCreatePipelineLayout");
    }

    VkShaderModuleCreateInfo module_info{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    module_info.codeSize = shader.spirv.size_bytes();
    module_info.pCode = shader.spirv.data();
    VkShaderModule module = VK_NULL_HANDLE;
    result = fn_.vkCreateShaderModule(device_, &module_info, nullptr, &module);
    if (result == VK_SUCCESS) {
        std::vector<VkSpecializationMapEntry> entries(specialization.size());
        for (std::uint32_t i = 0; i < entries.size(); ++i) entries[i] = {i, i * 4u, 4u};
        VkSpecializationInfo spec{static_cast<std::uint32_t>(entries.size()), entries.data(),
                                  specialization.size() * sizeof(std::uint32_t), specialization.data()};
        VkComputePipelineCreateInfo pipeline_info{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
        pipeline_info.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
        pipeline_info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
        pipeline_info.stage.module = module;
        pipeline_info.stage.pName = "main";
        pipeline_info.stage.pSpecializationInfo = entries.empty() ? nullptr : &spec;
        pipeline_info.layout = p.layout;
        const VkPipelineCache cache = pipeline_cache_ ? pipeline_cache_->handle() : VK_NULL_HANDLE;
        result = fn_.vkCreateComputePipelines(device_, cache, 1, &pipeline_info, nullptr, &p.pipeline);
        fn_.vkDestroyShaderModule(device_, module, nullptr);
    }
    if (result != VK_SUCCESS) {
        fn_.vkDestroyPipelineLayout(device_, p.layout, nullptr);
        fn_.vkDestroyDescriptorSetLayout(device_, p.set_layout, nullptr);
        throw Error(std::string("Vulkan: building the pipeline of shader ") + shader.name + " failed: " +
                    result_name(result), result);
    }
    return pipelines_.emplace(std::move(key), p).first->second;
}

}  // namespace pe::vk
