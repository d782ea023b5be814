#pragma once
#include <stdexcept>

namespace pe {

// A parameter or input the user gave is impossible: the CLI reports it and exits with code 2.
class InputError : public std::invalid_argument {
public:
    using std::invalid_argument::invalid_argument;
};

// The work does not fit the machine or device it was given: reported before anything is allocated.
class ResourceError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// A device failed: no Vulkan loader, no device, a lost device. The CLI exits with code 4.
class DeviceError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

}  // namespace pe
