#include "device_diagnostics.hpp"

#include <ostream>
#include <vector>

#include "vulkan/context.hpp"

namespace pe {

std::uint64_t validation_message_count() { return vk::validation_message_count(); }

int exit_status_after_validation(int status) { return vk::exit_status_after_validation(status); }

void describe_devices(std::ostream& out) {
    std::vector<vk::DeviceInfo> devices;
    try {
        devices = vk::enumerate_devices();
    } catch (const vk::Error& error) {
        out << "no Vulkan devices: " << error.what() << "\nthe CPU backend is available\n";
        return;
    }
    if (devices.empty()) out << "the Vulkan loader found no device; the CPU backend is available\n";
    for (const vk::DeviceInfo& d : devices) {
        out << "[" << d.index << "] " << d.name << "\n"
            << "    type " << d.type_name() << ", driver " << d.driver << ", Vulkan "
            << VK_API_VERSION_MAJOR(d.api_version) << "." << VK_API_VERSION_MINOR(d.api_version) << "."
            << VK_API_VERSION_PATCH(d.api_version) << "\n"
            << "    device-local memory " << (d.device_local_bytes >> 20) << " MiB"
            << (d.unified_memory ? " (unified with the host)" : "") << ", largest allocation "
            << (d.max_allocation_bytes >> 20) << " MiB\n"
            << "    maxStorageBufferRange " << (d.max_storage_buffer_range >> 20) << " MiB, "
            << "minStorageBufferOffsetAlignment " << d.min_storage_buffer_offset_alignment << "\n"
            << "    maxComputeWorkGroupCount.x " << d.max_workgroup_count_x << ", invocations "
            << d.max_workgroup_invocations << ", shared memory " << (d.max_shared_memory_bytes >> 10)
            << " KiB, push constants " << d.max_push_constant_bytes << " B, subgroup " << d.subgroup_size << "\n"
            << "    timestamps " << (d.timestamps ? "yes" : "no") << ", VK_KHR_push_descriptor "
            << (d.push_descriptors ? "yes" : "no") << ", bufferDeviceAddress "
            << (d.buffer_device_address ? "yes" : "no")
            << (d.usable() ? "" : "  (not usable by popengine: it lacks " + d.missing() + ")") << "\n";
    }
}

}  // namespace pe
