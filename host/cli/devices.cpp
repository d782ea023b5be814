#include <iostream>

#include "commands.hpp"
#include "flags.hpp"
#include "../device_diagnostics.hpp"

namespace pe::cli {

int run_devices(int argc, char** argv) {
    Flags flags("devices", "Lists the Vulkan devices the loader sees; the best usable one is what --backend auto picks.",
                {});
    flags.parse(argc, argv, 2);
    if (flags.help_requested()) {
        std::cout << flags.help();
        return 0;
    }
    describe_devices(std::cout);
    return 0;
}

}  // namespace pe::cli
