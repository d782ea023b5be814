// The loader, the instance and what each physical device offers: what a Context is made from, and what
// `popengine devices` lists.
#include "instance.hpp"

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

std::vector<VkQueueFamilyProperties> queue_families(const Functions& fn, VkPhysicalDevice device) {
    std::uint32_t count = 0;
    fn.vkGetPhysicalDeviceQueueFamilyProperties(device, &count, nullptr);
    std::vector<VkQueueFamilyProperties> families(count);
    fn.vkGetPhysicalDeviceQueueFamilyProperties(device, &count, families.data());
    families.resize(count);
    return families;
}

}  // namespace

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

void check(VkResult result, const char* call) {
    if (result != VK_SUCCESS) throw Error(std::string("Vulkan: ") + call + " failed: " + result_name(result), result);
}

void load_global(Functions& fn) {
    fn.vkGetInstanceProcAddr = open_loader();
#define POPENGINE_LOAD(name) fn.name = reinterpret_cast<PFN_##name>(fn.vkGetInstanceProcAddr(VK_NULL_HANDLE, #name));
    POPENGINE_VK_GLOBAL_FUNCTIONS(POPENGINE_LOAD)
#undef POPENGINE_LOAD
}

void load_device(Functions& fn, VkDevice device) {
#define POPENGINE_LOAD(name)                                                               \
    fn.name = reinterpret_cast<PFN_##name>(fn.vkGetDeviceProcAddr(device, #name));        \
    if (!fn.name) throw Error("Vulkan: the driver lacks " #name, VK_ERROR_INITIALIZATION_FAILED);
    POPENGINE_VK_DEVICE_FUNCTIONS(POPENGINE_LOAD)
#undef POPENGINE_LOAD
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

}  // namespace pe::vk
