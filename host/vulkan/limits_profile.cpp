#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <string>

#include "context.hpp"

namespace pe::vk {

DeviceInfo with_limits_profile(DeviceInfo info) {
    const char* value = std::getenv("POPENGINE_VULKAN_MINIMUM_LIMITS");
    if (!value || !*value || std::strcmp(value, "0") == 0) return info;
    if (std::strcmp(value, "1") != 0) {
        throw Error(std::string("POPENGINE_VULKAN_MINIMUM_LIMITS is '") + value + "'; expected 1 or 0");
    }
    info.max_storage_buffer_range = std::min<std::uint64_t>(info.max_storage_buffer_range, std::uint64_t(1) << 27);
    info.max_allocation_bytes = std::min<std::uint64_t>(info.max_allocation_bytes, std::uint64_t(1) << 30);
    info.max_workgroup_count_x = std::min<std::uint32_t>(info.max_workgroup_count_x, 65535);
    info.max_workgroup_invocations = std::min<std::uint32_t>(info.max_workgroup_invocations, 128);
    info.max_shared_memory_bytes = std::min<std::uint32_t>(info.max_shared_memory_bytes, 16384);
    info.max_push_constant_bytes = std::min<std::uint32_t>(info.max_push_constant_bytes, 128);
    // The largest the specification allows a device to require.
    info.min_storage_buffer_offset_alignment = std::max<std::uint64_t>(info.min_storage_buffer_offset_alignment, 256);
    info.non_coherent_atom_bytes = std::max<std::uint64_t>(info.non_coherent_atom_bytes, 256);
    return info;
}

}  // namespace pe::vk
