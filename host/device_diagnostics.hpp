#pragma once
// What drivers (the CLI, the Python module) learn of the devices without including the Vulkan core: the devices
// seen, the validation layer's message count and its effect on an exit status. Device failures reach them as
// pe::DeviceError (errors.hpp).
#include <cstdint>
#include <iosfwd>

namespace pe {

// Every Vulkan device the loader sees, with the limits popengine reads, or why there is none.
void describe_devices(std::ostream& out);

// Validation-layer messages so far in this process (0 where validation is off).
std::uint64_t validation_message_count();

// `status`, or 1 where it would be 0 but the validation layer reported a message (named on stderr).
int exit_status_after_validation(int status);

}  // namespace pe
