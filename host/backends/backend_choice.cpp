// Which backend a run gets: the one named, or for `auto` a Vulkan GPU where there is one, else the CPU.
#include <algorithm>
#include <iterator>
#include <ostream>

#include "../backend.hpp"
#include "../errors.hpp"
#include "../vulkan/context.hpp"

namespace pe {

BackendChoice parse_backend_choice(const std::string& name) {
    if (name == "cpu") return BackendChoice::cpu;
    if (name == "vulkan") return BackendChoice::vulkan;
    if (name == "auto") return BackendChoice::automatic;
    throw InputError("unknown backend '" + name + "' (expected cpu, vulkan or auto)");
}

namespace {

// True where a usable Vulkan device is a GPU (discrete, integrated, virtual or other). A CPU implementation
// (lavapipe) runs the kernels on the cores the CPU backend uses, with Vulkan's overheads on top, so `auto` takes
// the CPU backend there, saying so on `notices` in words that fit any caller (a flag, a keyword, an enum). Throws vk::Error where Vulkan cannot be opened.
bool fastest_device_is_a_gpu(std::ostream& notices) {
    const std::vector<vk::DeviceInfo> devices = vk::enumerate_devices();
    std::vector<vk::DeviceInfo> usable;
    std::copy_if(devices.begin(), devices.end(), std::back_inserter(usable), [](const auto& d) { return d.usable(); });
    if (usable.empty()) throw vk::Error("Vulkan: no device has a compute queue and VK_KHR_push_descriptor");
    if (std::any_of(usable.begin(), usable.end(), [](const auto& d) { return d.type != VK_PHYSICAL_DEVICE_TYPE_CPU; })) {
        return true;
    }
    notices << "popengine: the only Vulkan device is a CPU implementation (" << usable.front().name
            << "), slower than the CPU backend on the same cores; using the CPU backend (ask for the Vulkan backend "
               "by name to use it anyway)\n";
    return false;
}

}  // namespace

std::unique_ptr<Backend> make_backend(const BackendOptions& options, std::ostream& notices) {
    switch (options.choice) {
        case BackendChoice::cpu: return make_cpu_backend(options.cpu_threads);
        case BackendChoice::vulkan: return make_vulkan_backend(options.device_index);
        case BackendChoice::automatic:
            try {
                if (options.device_index || fastest_device_is_a_gpu(notices)) return make_vulkan_backend(options.device_index);
            } catch (const vk::Error& error) {
                notices << "popengine: no usable Vulkan device (" << error.what() << "); using the CPU backend\n";
            }
            return make_cpu_backend(options.cpu_threads);
    }
    throw InputError("unknown backend choice");
}

}  // namespace pe
