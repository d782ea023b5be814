#include "vulkan/context.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <utility>

namespace pe::vk {
namespace {

const char* const kValidationLayer = "VK_LAYER_KHRONOS_validation";
// A dispatch on a real device takes milliseconds; on lavapipe the largest batches take seconds. A fence that
// has not signalled after this long means a hung or lost device.
const std::uint64_t kFenceTimeoutNs = 600ull * 1000 * 1000 * 1000;

std::string result_name(VkResult result) {
    switch (result) {
        case VK_SUCCESS: return "VK_SUCCESS";
        case VK_TIMEOUT: return "VK_TIMEOUT";
        case VK_ERROR_OUT_OF_HOST_MEMORY: return "VK_ERROR_OUT_OF_HOST_MEMORY";
        case VK_ERROR_OUT_OF_DEVICE_MEMORY: return "VK_ERROR_OUT_OF_DEVICE_MEMORY";
        case VK_ERROR_INITIALIZATION_FAILED: return "VK_ERROR_INITIALIZATION_FAILED";
        case VK_ERROR_DEVICE_LOST: return "VK_ERROR_DEVICE_LOST";
        case VK_ERROR_LAYER_NOT_PRESENT: return "VK_ERROR_LAYER_NOT_PRESENT";
        case VK_ERROR_EXTENSION_NOT_PRESENT: return "VK_ERROR_EXTENSION_NOT_PRESENT";
        case VK_ERROR_FEATURE_NOT_PRESENT: return "VK_ERROR_FEATURE_NOT_PRESENT";
        case VK_ERROR_INCOMPATIBLE_DRIVER: return "VK_ERROR_INCOMPATIBLE_DRIVER";
        case VK_ERROR_TOO_MANY_OBJECTS: return "VK_ERROR_TOO_MANY_OBJECTS";
        default: return "VkResult " + std::to_string(static_cast<int>(result));
    }
}

// Test seam, for fault injection only: lavapipe cannot lose its device, so POPENGINE_INJECT_DEVICE_LOST_AFTER=N
// lets the first N submissions of the process finish and makes every later one report VK_ERROR_DEVICE_LOST from
// its fence wait, as a driver reports a lost device. The tests use it to show what a user sees on a lost device.
bool device_lost_injected() {
    const char* after = std::getenv("POPENGINE_INJECT_DEVICE_LOST_AFTER");
    if (!after || !*after) return false;
    static std::atomic<std::uint64_t> submissions{0};
    return ++submissions > std::strtoull(after, nullptr, 10);
}

// Test seam: lavapipe's queue has timestamps, so the host-timer fallback of a queue family without them never
// runs there. POPENGINE_VULKAN_NO_TIMESTAMPS=1 makes the Context treat its queue as having none.
bool no_timestamps_requested() {
    const char* value = std::getenv("POPENGINE_VULKAN_NO_TIMESTAMPS");
    return value && *value && std::strcmp(value, "0") != 0;
}

void check(VkResult result, const char* call) {
    if (result != VK_SUCCESS) throw Error(std::string("Vulkan: ") + call + " failed: " + result_name(result), result);
}

// The loader is never closed: unloading it under live layers is not safe, and dlopen of an open library
// only takes another reference.
PFN_vkGetInstanceProcAddr open_loader() {
    const char* override_path = std::getenv("POPENGINE_VULKAN_LOADER");
    const char* path = override_path && *override_path ? override_path : "libvulkan.so.1";
    void* library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    auto get_proc = library ? reinterpret_cast<PFN_vkGetInstanceProcAddr>(dlsym(library, "vkGetInstanceProcAddr"))
                            : nullptr;
    if (!get_proc) {
        throw Error(std::string("Vulkan: no Vulkan loader could be opened (") + path +
                        "); install libvulkan1 and a driver (mesa-vulkan-drivers for software Vulkan), "
                        "or use --backend cpu",
                    VK_ERROR_INITIALIZATION_FAILED);
    }
    return get_proc;
}

void load_global(Functions& fn) {
    fn.vkGetInstanceProcAddr = open_loader();
#define POPENGINE_LOAD(name) fn.name = reinterpret_cast<PFN_##name>(fn.vkGetInstanceProcAddr(VK_NULL_HANDLE, #name));
    POPENGINE_VK_GLOBAL_FUNCTIONS(POPENGINE_LOAD)
#undef POPENGINE_LOAD
}

void load_instance(Functions& fn, VkInstance instance) {
#define POPENGINE_LOAD(name)                                                                   \
    fn.name = reinterpret_cast<PFN_##name>(fn.vkGetInstanceProcAddr(instance, #name));        \
    if (!fn.name) throw Error("Vulkan: the loader lacks " #name, VK_ERROR_INITIALIZATION_FAILED);
    POPENGINE_VK_INSTANCE_FUNCTIONS(POPENGINE_LOAD)
#undef POPENGINE_LOAD
#define POPENGINE_LOAD_OPTIONAL(name) fn.name = reinterpret_cast<PFN_##name>(fn.vkGetInstanceProcAddr(instance, #name));
    POPENGINE_VK_DEBUG_FUNCTIONS(POPENGINE_LOAD_OPTIONAL)
#undef POPENGINE_LOAD_OPTIONAL
}

void load_device(Functions& fn, VkDevice device) {
#define POPENGINE_LOAD(name)                                                               \
    fn.name = reinterpret_cast<PFN_##name>(fn.vkGetDeviceProcAddr(device, #name));        \
    if (!fn.name) throw Error("Vulkan: the driver lacks " #name, VK_ERROR_INITIALIZATION_FAILED);
    POPENGINE_VK_DEVICE_FUNCTIONS(POPENGINE_LOAD)
#undef POPENGINE_LOAD
}

bool has_layer(const Functions& fn, const char* name) {
    std::uint32_t count = 0;
    fn.vkEnumerateInstanceLayerProperties(&count, nullptr);
    std::vector<VkLayerProperties> layers(count);
    fn.vkEnumerateInstanceLayerProperties(&count, layers.data());
    return std::any_of(layers.begin(), layers.end(), [&](const auto& l) { return std::strcmp(l.layerName, name) == 0; });
}

bool has_instance_extension(const Functions& fn, const char* layer, const char* name) {
    std::uint32_t count = 0;
    fn.vkEnumerateInstanceExtensionProperties(layer, &count, nullptr);
    std::vector<VkExtensionProperties> extensions(count);
    fn.vkEnumerateInstanceExtensionProperties(layer, &count, extensions.data());
    return std::any_of(extensions.begin(), extensions.end(),
                       [&](const auto& e) { return std::strcmp(e.extensionName, name) == 0; });
}

std::atomic<std::uint64_t> validation_messages{0};
std::atomic<ValidationHook> validation_hook{nullptr};

// The loader reports through the same messenger (general messages such as "Found no drivers!" when no instance
// can be made, which the caller already turns into an Error): those are printed, but only the layer's findings
// about popengine's use of Vulkan are counted and handed to the hook.
VKAPI_ATTR VkBool32 VKAPI_CALL count_validation_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                         VkDebugUtilsMessageTypeFlagsEXT types,
                                                         const VkDebugUtilsMessengerCallbackDataEXT* data, void*) {
    const char* level = severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT ? "error" : "warning";
    const char* message = data->pMessage ? data->pMessage : "";
    const bool finding = (types & (VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                                   VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT)) != 0;
    std::cerr << "popengine: Vulkan " << (finding ? "validation " : "") << level << ": " << message << '\n';
    if (!finding) return VK_FALSE;
    ++validation_messages;
    if (ValidationHook hook = validation_hook.load()) hook(data->pMessageIdName ? data->pMessageIdName : "", message);
    return VK_FALSE;
}

VkInstance create_instance(Functions& fn, bool validation, VkDebugUtilsMessengerEXT* messenger) {
    VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
    app.pApplicationName = "popengine";
    app.pEngineName = "popengine";
    app.apiVersion = VK_API_VERSION_1_2;

    std::vector<const char*> layers;
    std::vector<const char*> extensions;
    VkDebugUtilsMessengerCreateInfoEXT messenger_info{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
    VkValidationFeaturesEXT features{VK_STRUCTURE_TYPE_VALIDATION_FEATURES_EXT};
    const VkValidationFeatureEnableEXT enabled_features[] = {VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT};
    const void* next = nullptr;
    if (validation) {
        if (!has_layer(fn, kValidationLayer)) {
            throw Error("Vulkan: POPENGINE_VALIDATION is set but the Khronos validation layer is not installed "
                        "(apt-get install vulkan-validationlayers)", VK_ERROR_LAYER_NOT_PRESENT);
        }
        layers.push_back(kValidationLayer);
        extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
        messenger_info.messageSeverity =
            VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
        messenger_info.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                                     VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                                     VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
        messenger_info.pfnUserCallback = count_validation_message;
        next = &messenger_info;
        if (has_instance_extension(fn, kValidationLayer, VK_EXT_VALIDATION_FEATURES_EXTENSION_NAME)) {
            extensions.push_back(VK_EXT_VALIDATION_FEATURES_EXTENSION_NAME);
            features.enabledValidationFeatureCount = 1;
            features.pEnabledValidationFeatures = enabled_features;
            features.pNext = next;
            next = &features;
        }
    }
    VkInstanceCreateInfo info{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
    info.pNext = next;
    info.pApplicationInfo = &app;
    info.enabledLayerCount = static_cast<std::uint32_t>(layers.size());
    info.ppEnabledLayerNames = layers.data();
    info.enabledExtensionCount = static_cast<std::uint32_t>(extensions.size());
    info.ppEnabledExtensionNames = extensions.data();
    VkInstance instance = VK_NULL_HANDLE;
    const VkResult created = fn.vkCreateInstance(&info, nullptr, &instance);
    if (created == VK_ERROR_INCOMPATIBLE_DRIVER) {
        throw Error("Vulkan: the loader found no Vulkan driver (VK_ERROR_INCOMPATIBLE_DRIVER); install one "
                    "(mesa-vulkan-drivers for software Vulkan) or use --backend cpu", created);
    }
    check(created, "vkCreateInstance");
    load_instance(fn, instance);
    if (validation) {
        if (!fn.vkCreateDebugUtilsMessengerEXT) throw Error("Vulkan: validation is on but VK_EXT_debug_utils is missing");
        check(fn.vkCreateDebugUtilsMessengerEXT(instance, &messenger_info, nullptr, messenger),
              "vkCreateDebugUtilsMessengerEXT");
    }
    return instance;
}

std::vector<VkPhysicalDevice> physical_devices(const Functions& fn, VkInstance instance) {
    std::uint32_t count = 0;
    check(fn.vkEnumeratePhysicalDevices(instance, &count, nullptr), "vkEnumeratePhysicalDevices");
    std::vector<VkPhysicalDevice> devices(count);
    check(fn.vkEnumeratePhysicalDevices(instance, &count, devices.data()), "vkEnumeratePhysicalDevices");
    devices.resize(count);
    return devices;
}

std::vector<VkQueueFamilyProperties> queue_families(const Functions& fn, VkPhysicalDevice device) {
    std::uint32_t count = 0;
    fn.vkGetPhysicalDeviceQueueFamilyProperties(device, &count, nullptr);
    std::vector<VkQueueFamilyProperties> families(count);
    fn.vkGetPhysicalDeviceQueueFamilyProperties(device, &count, families.data());
    families.resize(count);
    return families;
}

std::optional<std::uint32_t> compute_queue_family(const Functions& fn, VkPhysicalDevice device) {
    const std::vector<VkQueueFamilyProperties> families = queue_families(fn, device);
    for (std::uint32_t i = 0; i < families.size(); ++i) {
        if (families[i].queueFlags & VK_QUEUE_COMPUTE_BIT) return i;
    }
    return std::nullopt;
}

DeviceInfo describe(const Functions& fn, VkPhysicalDevice device, std::uint32_t index) {
    VkPhysicalDeviceDriverProperties driver{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES};
    VkPhysicalDeviceSubgroupProperties subgroup{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES};
    VkPhysicalDeviceMaintenance3Properties maintenance3{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_3_PROPERTIES};
    subgroup.pNext = &maintenance3;
    VkPhysicalDeviceProperties basic{};
    fn.vkGetPhysicalDeviceProperties(device, &basic);
    if (basic.apiVersion >= VK_API_VERSION_1_2) maintenance3.pNext = &driver;
    VkPhysicalDeviceProperties2 properties{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
    properties.pNext = &subgroup;
    fn.vkGetPhysicalDeviceProperties2(device, &properties);
    const VkPhysicalDeviceLimits& limits = properties.properties.limits;

    DeviceInfo info;
    info.index = index;
    info.name = properties.properties.deviceName;
    info.type = properties.properties.deviceType;
    info.driver = basic.apiVersion >= VK_API_VERSION_1_2 ? std::string(driver.driverName) + " " + driver.driverInfo
                                                          : "unknown";
    info.api_version = properties.properties.apiVersion;
    info.max_storage_buffer_range = limits.maxStorageBufferRange;
    info.min_storage_buffer_offset_alignment = limits.minStorageBufferOffsetAlignment;
    info.non_coherent_atom_bytes = limits.nonCoherentAtomSize;
    info.max_workgroup_count_x = limits.maxComputeWorkGroupCount[0];
    info.max_workgroup_invocations = limits.maxComputeWorkGroupInvocations;
    info.max_shared_memory_bytes = limits.maxComputeSharedMemorySize;
    info.max_push_constant_bytes = limits.maxPushConstantsSize;
    info.max_allocation_bytes = maintenance3.maxMemoryAllocationSize;
    info.subgroup_size = subgroup.subgroupSize;
    info.timestamp_period_ns = limits.timestampPeriod;
    info.pipeline_cache_key = {basic.vendorID, basic.deviceID, basic.driverVersion, {}};
    std::memcpy(info.pipeline_cache_key.uuid.data(), basic.pipelineCacheUUID, VK_UUID_SIZE);

    VkPhysicalDeviceMemoryProperties memory{};
    fn.vkGetPhysicalDeviceMemoryProperties(device, &memory);
    for (std::uint32_t h = 0; h < memory.memoryHeapCount; ++h) {
        if (memory.memoryHeaps[h].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT) {
            info.device_local_bytes = std::max<std::uint64_t>(info.device_local_bytes, memory.memoryHeaps[h].size);
        }
    }
    const VkMemoryPropertyFlags unified = VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT | VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT;
    for (std::uint32_t t = 0; t < memory.memoryTypeCount; ++t) {
        if ((memory.memoryTypes[t].propertyFlags & unified) == unified) info.unified_memory = true;
    }

    std::uint32_t count = 0;
    fn.vkEnumerateDeviceExtensionProperties(device, nullptr, &count, nullptr);
    std::vector<VkExtensionProperties> extensions(count);
    fn.vkEnumerateDeviceExtensionProperties(device, nullptr, &count, extensions.data());
    info.push_descriptors = std::any_of(extensions.begin(), extensions.end(), [](const auto& e) {
        return std::strcmp(e.extensionName, VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME) == 0;
    });
    if (basic.apiVersion >= VK_API_VERSION_1_2) {
        VkPhysicalDeviceBufferDeviceAddressFeatures address{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_BUFFER_DEVICE_ADDRESS_FEATURES};
        VkPhysicalDeviceFeatures2 features{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
        features.pNext = &address;
        fn.vkGetPhysicalDeviceFeatures2(device, &features);
        info.buffer_device_address = address.bufferDeviceAddress == VK_TRUE;
    }
    const std::optional<std::uint32_t> family = compute_queue_family(fn, device);
    info.has_compute_queue = family.has_value();
    if (family) {
        info.timestamp_valid_bits = queue_families(fn, device)[*family].timestampValidBits;
        info.timestamps = info.timestamp_valid_bits > 0 && info.timestamp_period_ns > 0;
    }
    return with_limits_profile(std::move(info));
}

int type_rank(VkPhysicalDeviceType type) {
    switch (type) {
        case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 4;
        case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 3;
        case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
        case VK_PHYSICAL_DEVICE_TYPE_CPU: return 1;
        default: return 0;
    }
}

}  // namespace

std::string DeviceInfo::type_name() const {
    switch (type) {
        case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return "discrete GPU";
        case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return "integrated GPU";
        case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return "virtual GPU";
        case VK_PHYSICAL_DEVICE_TYPE_CPU: return "CPU";
        default: return "other";
    }
}

std::string DeviceInfo::missing() const {
    std::string lacks;
    auto add = [&](bool present, const char* what) {
        if (!present) lacks += (lacks.empty() ? "" : ", ") + std::string(what);
    };
    add(has_compute_queue, "a compute queue");
    add(push_descriptors, "VK_KHR_push_descriptor");
    add(buffer_device_address, "bufferDeviceAddress");
    return lacks;
}

std::uint64_t validation_message_count() { return validation_messages.load(); }

void set_validation_hook(ValidationHook hook) { validation_hook = hook; }

int exit_status_after_validation(int status) {
    const std::uint64_t messages = validation_messages.load();
    if (status != 0 || messages == 0) return status;
    std::cerr << "popengine: the Vulkan validation layer reported " << messages
              << " message(s) (POPENGINE_VALIDATION is set), so the run fails\n";
    return 1;
}

bool validation_requested() {
    const char* value = std::getenv("POPENGINE_VALIDATION");
    return value && *value && std::strcmp(value, "0") != 0;
}

std::vector<DeviceInfo> enumerate_devices() {
    Functions fn;
    load_global(fn);
    VkInstance instance = create_instance(fn, false, nullptr);
    std::vector<DeviceInfo> infos;
    try {
        std::uint32_t index = 0;
        for (VkPhysicalDevice device : physical_devices(fn, instance)) infos.push_back(describe(fn, device, index++));
    } catch (...) {
        fn.vkDestroyInstance(instance, nullptr);
        throw;
    }
    fn.vkDestroyInstance(instance, nullptr);
    return infos;
}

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

void Context::upload(Buffer& buffer, VkDeviceSize offset, const void* data, VkDeviceSize bytes) {
    if (bytes == 0) return;
    if (buffer.mapped()) {
        std::memcpy(static_cast<char*>(buffer.mapped()) + offset, data, bytes);
        buffer.flush();
        return;
    }
    Buffer staging(*this, bytes, MemoryUse::upload);
    std::memcpy(staging.mapped(), data, bytes);
    staging.flush();
    Sequence copy(*this);
    copy.copy(staging, 0, buffer, offset, bytes).run();
}

void Context::download(const Buffer& buffer, VkDeviceSize offset, void* data, VkDeviceSize bytes) {
    if (bytes == 0) return;
    if (buffer.mapped()) {
        buffer.invalidate();
        std::memcpy(data, static_cast<const char*>(buffer.mapped()) + offset, bytes);
        return;
    }
    Buffer staging(*this, bytes, MemoryUse::readback);
    Sequence copy(*this);
    copy.copy(buffer, offset, staging, 0, bytes).run();
    staging.invalidate();
    std::memcpy(data, staging.mapped(), bytes);
}

Buffer::Buffer(Context& context, VkDeviceSize bytes, MemoryUse use) : context_(&context), size_(bytes) {
    const Functions& fn = context.fn();
    const DeviceInfo& info = context.device_info();
    if (bytes == 0) throw Error("Vulkan: a buffer of 0 bytes was requested");
    if (bytes > info.max_allocation_bytes) {
        throw Error("Vulkan: a buffer of " + std::to_string(bytes) + " bytes exceeds the device's largest allocation (" +
                    std::to_string(info.max_allocation_bytes) + " bytes)", VK_ERROR_OUT_OF_DEVICE_MEMORY);
    }
    VkBufferCreateInfo buffer_info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    buffer_info.size = bytes;
    buffer_info.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT |
                        VK_BUFFER_USAGE_TRANSFER_DST_BIT | VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT |
                        VK_BUFFER_USAGE_SHADER_DEVICE_ADDRESS_BIT;
    buffer_info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    check(fn.vkCreateBuffer(context.device(), &buffer_info, nullptr, &buffer_), "vkCreateBuffer");
    try {
        VkMemoryRequirements requirements{};
        fn.vkGetBufferMemoryRequirements(context.device(), buffer_, &requirements);
        VkMemoryAllocateFlagsInfo flags_info{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_FLAGS_INFO};
        flags_info.flags = VK_MEMORY_ALLOCATE_DEVICE_ADDRESS_BIT;
        VkMemoryAllocateInfo allocate{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
        allocate.pNext = &flags_info;
        allocate.allocationSize = requirements.size;
        allocate.memoryTypeIndex = context.memory_type_for(requirements.memoryTypeBits, use);
        VkResult result = fn.vkAllocateMemory(context.device(), &allocate, nullptr, &memory_);
        if (result != VK_SUCCESS) {
            throw Error("Vulkan: allocating " + std::to_string(requirements.size) + " bytes of device memory failed: " +
                        result_name(result), result);
        }
        check(fn.vkBindBufferMemory(context.device(), buffer_, memory_, 0), "vkBindBufferMemory");
        const VkMemoryPropertyFlags flags = context.memory_flags_for(allocate.memoryTypeIndex, use);
        if (flags & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) {
            check(fn.vkMapMemory(context.device(), memory_, 0, VK_WHOLE_SIZE, 0, &mapped_), "vkMapMemory");
            coherent_ = (flags & VK_MEMORY_PROPERTY_HOST_COHERENT_BIT) != 0;
            if (context.simulates_discrete_memory()) shadow_ = std::make_unique<NonCoherentShadow>(mapped_, bytes);
            if (shadow_) mapped_ = shadow_->host();
        }
    } catch (...) {
        release();
        throw;
    }
}

VkDeviceAddress Buffer::device_address() const {
    const VkBufferDeviceAddressInfo info{VK_STRUCTURE_TYPE_BUFFER_DEVICE_ADDRESS_INFO, nullptr, buffer_};
    return context_->fn().vkGetBufferDeviceAddress(context_->device(), &info);
}

// The whole allocation: VK_WHOLE_SIZE from 0 needs no rounding to nonCoherentAtomSize.
void Buffer::flush() const {
    if (!mapped_ || coherent_) return;
    if (shadow_) shadow_->flush();
    const VkMappedMemoryRange range{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE, nullptr, memory_, 0, VK_WHOLE_SIZE};
    check(context_->fn().vkFlushMappedMemoryRanges(context_->device(), 1, &range), "vkFlushMappedMemoryRanges");
}

void Buffer::invalidate() const {
    if (!mapped_ || coherent_) return;
    const VkMappedMemoryRange range{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE, nullptr, memory_, 0, VK_WHOLE_SIZE};
    check(context_->fn().vkInvalidateMappedMemoryRanges(context_->device(), 1, &range),
          "vkInvalidateMappedMemoryRanges");
    if (shadow_) shadow_->invalidate();
}

Buffer::Buffer(Buffer&& other) noexcept { *this = std::move(other); }

Buffer& Buffer::operator=(Buffer&& other) noexcept {
    if (this != &other) {
        release();
        context_ = std::exchange(other.context_, nullptr);
        buffer_ = std::exchange(other.buffer_, VK_NULL_HANDLE);
        memory_ = std::exchange(other.memory_, VK_NULL_HANDLE);
        size_ = std::exchange(other.size_, 0);
        mapped_ = std::exchange(other.mapped_, nullptr);
        coherent_ = std::exchange(other.coherent_, true);
        shadow_ = std::move(other.shadow_);
    }
    return *this;
}

Buffer::~Buffer() { release(); }

void Buffer::release() {
    if (!context_) return;
    const Functions& fn = context_->fn();
    if (buffer_) fn.vkDestroyBuffer(context_->device(), buffer_, nullptr);
    if (memory_) fn.vkFreeMemory(context_->device(), memory_, nullptr);
    buffer_ = VK_NULL_HANDLE;
    memory_ = VK_NULL_HANDLE;
    mapped_ = nullptr;
    shadow_.reset();
    context_ = nullptr;
}

Sequence::Sequence(Context& context) : context_(context) {
    const Functions& fn = context.fn();
    VkCommandBufferAllocateInfo allocate{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    allocate.commandPool = context.command_pool();
    allocate.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    allocate.commandBufferCount = 1;
    check(fn.vkAllocateCommandBuffers(context.device(), &allocate, &commands_), "vkAllocateCommandBuffers");
    VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    check(fn.vkBeginCommandBuffer(commands_, &begin), "vkBeginCommandBuffer");
    VkFenceCreateInfo fence{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    check(fn.vkCreateFence(context.device(), &fence, nullptr, &fence_), "vkCreateFence");
    if (context.device_info().timestamps) {
        VkQueryPoolCreateInfo pool{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
        pool.queryType = VK_QUERY_TYPE_TIMESTAMP;
        pool.queryCount = 2;
        check(fn.vkCreateQueryPool(context.device(), &pool, nullptr, &timestamps_), "vkCreateQueryPool");
        fn.vkCmdResetQueryPool(commands_, timestamps_, 0, 2);
        fn.vkCmdWriteTimestamp(commands_, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, timestamps_, 0);
    }
}

Sequence::~Sequence() {
    const Functions& fn = context_.fn();
    // A command buffer is freed only once the device is done with it: a hung one is left to the device, and a
    // lost device's wait has nothing left to report.
    if (hung_) return;
    if (pending_) fn.vkWaitForFences(context_.device(), 1, &fence_, VK_TRUE, kFenceTimeoutNs);
    if (recording_) fn.vkEndCommandBuffer(commands_);
    fn.vkDestroyFence(context_.device(), fence_, nullptr);
    if (timestamps_) fn.vkDestroyQueryPool(context_.device(), timestamps_, nullptr);
    fn.vkFreeCommandBuffers(context_.device(), context_.command_pool(), 1, &commands_);
}

Sequence& Sequence::dispatch(const Pipeline& pipeline, std::span<const BufferRange> bindings,
                             const void* push_constants, std::uint32_t groups_x) {
    if (!recording_) throw Error("Vulkan: a Sequence cannot be extended after it has run");
    const std::uint32_t limit = context_.device_info().max_workgroup_count_x;
    if (groups_x == 0 || groups_x > limit) {
        throw Error(std::string("Vulkan: dispatch of ") + std::to_string(groups_x) + " workgroups of shader " +
                    pipeline.shader->name + " is outside 1.." + std::to_string(limit));
    }
    bind(pipeline, bindings, push_constants);
    context_.fn().vkCmdDispatch(commands_, groups_x, 1, 1);
    return *this;
}

Sequence& Sequence::dispatch_indirect(const Pipeline& pipeline, std::span<const BufferRange> bindings,
                                      const void* push_constants, const Buffer& counts, VkDeviceSize offset) {
    if (!recording_) throw Error("Vulkan: a Sequence cannot be extended after it has run");
    bind(pipeline, bindings, push_constants);
    context_.fn().vkCmdDispatchIndirect(commands_, counts.handle(), offset);
    return *this;
}

void Sequence::bind(const Pipeline& pipeline, std::span<const BufferRange> bindings, const void* push_constants) {
    if (bindings.size() != pipeline.shader->storage_buffers) {
        throw Error(std::string("Vulkan: shader ") + pipeline.shader->name + " takes " +
                    std::to_string(pipeline.shader->storage_buffers) + " buffers, " +
                    std::to_string(bindings.size()) + " given");
    }
    const Functions& fn = context_.fn();
    std::vector<VkDescriptorBufferInfo> infos(bindings.size());
    std::vector<VkWriteDescriptorSet> writes(bindings.size());
    for (std::uint32_t b = 0; b < bindings.size(); ++b) {
        infos[b] = {bindings[b].buffer->handle(), bindings[b].offset, bindings[b].bytes};
        writes[b] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
        writes[b].dstBinding = b;
        writes[b].descriptorCount = 1;
        writes[b].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
        writes[b].pBufferInfo = &infos[b];
    }
    fn.vkCmdBindPipeline(commands_, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.pipeline);
    fn.vkCmdPushDescriptorSetKHR(commands_, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.layout, 0,
                                 static_cast<std::uint32_t>(writes.size()), writes.data());
    if (pipeline.shader->push_constant_bytes) {
        fn.vkCmdPushConstants(commands_, pipeline.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0,
                              pipeline.shader->push_constant_bytes, push_constants);
    }
}

Sequence& Sequence::barrier() {
    if (!recording_) throw Error("Vulkan: a Sequence cannot be extended after it has run");
    VkMemoryBarrier barrier{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    barrier.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
    barrier.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_READ_BIT |
                            VK_ACCESS_TRANSFER_WRITE_BIT | VK_ACCESS_INDIRECT_COMMAND_READ_BIT;
    const VkPipelineStageFlags stages = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT;
    context_.fn().vkCmdPipelineBarrier(commands_, stages, stages | VK_PIPELINE_STAGE_DRAW_INDIRECT_BIT, 0, 1, &barrier,
                                       0, nullptr, 0, nullptr);
    return *this;
}

Sequence& Sequence::copy(const Buffer& source, VkDeviceSize source_offset, const Buffer& destination,
                         VkDeviceSize destination_offset, VkDeviceSize bytes) {
    if (!recording_) throw Error("Vulkan: a Sequence cannot be extended after it has run");
    VkBufferCopy region{source_offset, destination_offset, bytes};
    context_.fn().vkCmdCopyBuffer(commands_, source.handle(), destination.handle(), 1, &region);
    return *this;
}

void Sequence::submit() {
    const Functions& fn = context_.fn();
    if (pending_ || hung_) throw Error("Vulkan: a Sequence was submitted again before its last submission finished");
    if (recording_) {
        // The host reads results after the fence: make every write of the recording visible to it.
        VkMemoryBarrier to_host{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
        to_host.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
        to_host.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
        fn.vkCmdPipelineBarrier(commands_, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                                VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &to_host, 0, nullptr, 0, nullptr);
        if (timestamps_) fn.vkCmdWriteTimestamp(commands_, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, timestamps_, 1);
        check(fn.vkEndCommandBuffer(commands_), "vkEndCommandBuffer");
        recording_ = false;
    }
    VkSubmitInfo submit{VK_STRUCTURE_TYPE_SUBMIT_INFO};
    submit.commandBufferCount = 1;
    submit.pCommandBuffers = &commands_;
    check(fn.vkQueueSubmit(context_.queue(), 1, &submit, fence_), "vkQueueSubmit");
    pending_ = true;
}

void Sequence::wait() {
    if (!pending_) throw Error("Vulkan: wait() on a Sequence that was not submitted");
    const Functions& fn = context_.fn();
    const VkResult waited = fn.vkWaitForFences(context_.device(), 1, &fence_, VK_TRUE, kFenceTimeoutNs);
    if (waited == VK_TIMEOUT) {
        // The device may still use the command buffer: it is neither resubmitted nor freed (nor waited for again).
        hung_ = true;
        throw Error("Vulkan: the device did not finish a submission within 600 s (hung device)", VK_TIMEOUT);
    }
    pending_ = false;
    check(waited, "vkWaitForFences");
    check(fn.vkResetFences(context_.device(), 1, &fence_), "vkResetFences");
    // After the reset, so that the injected fault leaves every Vulkan object valid.
    if (device_lost_injected()) check(VK_ERROR_DEVICE_LOST, "vkWaitForFences");
    ran_ = true;
    // After the fence the results are available: reading them waits for nothing.
    if (const std::optional<std::array<std::uint64_t, 2>> stamps = last_run_stamps()) context_.add_device_time(*stamps);
}

std::optional<std::array<std::uint64_t, 2>> Sequence::last_run_stamps() const {
    if (!timestamps_ || !ran_) return std::nullopt;
    std::array<std::uint64_t, 2> stamps{};
    VkResult result = context_.fn().vkGetQueryPoolResults(context_.device(), timestamps_, 0, 2, sizeof(stamps),
                                                          stamps.data(), sizeof(std::uint64_t), VK_QUERY_RESULT_64_BIT);
    if (result != VK_SUCCESS) return std::nullopt;
    return stamps;
}

std::optional<double> Sequence::last_run_device_ns() const {
    const std::optional<std::array<std::uint64_t, 2>> stamps = last_run_stamps();
    if (!stamps) return std::nullopt;
    // Only the low timestampValidBits bits count, so the difference is taken modulo 2^bits (a counter that wrapped).
    const std::uint32_t bits = context_.device_info().timestamp_valid_bits;
    const std::uint64_t mask = bits >= 64 ? ~std::uint64_t(0) : (std::uint64_t(1) << bits) - 1;
    return static_cast<double>(((*stamps)[1] - (*stamps)[0]) & mask) * context_.device_info().timestamp_period_ns;
}

void Context::add_device_time(const std::array<std::uint64_t, 2>& stamps) {
    const double tick_ns = info_.timestamp_period_ns;
    if (info_.timestamp_valid_bits < 64) {
        const std::uint64_t mask = (std::uint64_t(1) << info_.timestamp_valid_bits) - 1;
        device_ns_ += static_cast<double>((stamps[1] - stamps[0]) & mask) * tick_ns;
        return;
    }
    device_ns_ += static_cast<double>(busy_ticks_.add(stamps[0], stamps[1])) * tick_ns;
}

std::uint64_t BusyTicks::add(std::uint64_t start, std::uint64_t end) {
    if (end <= start) return 0;
    std::uint64_t covered = 0;
    for (auto [first, last] : recent_) {
        if (first < end && start < last) covered += std::min(end, last) - std::max(start, first);
    }
    // Merged into the disjoint, start-ordered list in place (no allocation once it holds kRecent + 1); the
    // latest few kept.
    recent_.insert(std::upper_bound(recent_.begin(), recent_.end(), std::pair(start, end)), {start, end});
    std::size_t kept = 0;
    for (std::size_t i = 1; i < recent_.size(); ++i) {
        if (recent_[i].first <= recent_[kept].second) {
            recent_[kept].second = std::max(recent_[kept].second, recent_[i].second);
        } else {
            recent_[++kept] = recent_[i];
        }
    }
    recent_.resize(kept + 1);
    if (recent_.size() > kRecent) recent_.erase(recent_.begin(), recent_.end() - kRecent);
    return end - start - covered;
}

}  // namespace pe::vk
