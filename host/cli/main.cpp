// popengine's command line: one subcommand per job, each with a table of flags (cli/flags.hpp).
#include <atomic>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <map>
#include <new>
#include <string>

#include "commands.hpp"
#include "output_paths.hpp"
#include "../printable.hpp"
#include "../device_diagnostics.hpp"
#include "../errors.hpp"

namespace {

// The size of the last allocation that failed, for the out-of-memory message: std::bad_alloc does not say.
std::atomic<std::size_t> failed_allocation_bytes{0};

const std::map<std::string, std::pair<int (*)(int, char**), const char*>> kCommands = {
    {"devices", {pe::cli::run_devices, "list the Vulkan devices popengine sees, with the limits that matter"}},
    {"inspect", {pe::cli::run_inspect, "what popengine sees in a BVH walk: joints, T-pose, heel strikes, cycle, channels"}},
    {"learn", {pe::cli::run_learn, "the main job: learn a walk with GA and QL, write a results folder"}},
    {"ga", {pe::cli::run_ga, "the paper's GA controller on a reference motion (default: the bundled walk)"}},
    {"ql", {pe::cli::run_ql, "the paper's Q-learning controller on a reference motion, B characters at once"}},
    {"demo", {pe::cli::run_demo, "cost evaluation of a random batch on both backends, with throughput"}},
};

void print_usage(std::ostream& out) {
    out << "usage: popengine <command> [flags]   (popengine <command> --help for its flags)\n\ncommands:\n";
    for (const auto& [name, command] : kCommands) out << "  " << name << "  " << command.second << "\n";
}

}  // namespace

// Not under AddressSanitizer, whose own allocation functions must pair with what the Vulkan layers it loads
// call (with these, the validation layer frees through ours what ASan's operator new gave it).
#if !defined(__SANITIZE_ADDRESS__)
// The replaceable global allocation functions, as the default ones but remembering a failed size; the array,
// nothrow and aligned forms of the standard library call these or free() as the defaults do.
void* operator new(std::size_t bytes) {
    for (;;) {
        if (void* memory = std::malloc(bytes ? bytes : 1)) return memory;
        if (std::new_handler handler = std::get_new_handler()) {
            handler();
            continue;
        }
        failed_allocation_bytes = bytes;
        throw std::bad_alloc();
    }
}
void operator delete(void* memory) noexcept { std::free(memory); }
void operator delete(void* memory, std::size_t) noexcept { std::free(memory); }
#endif

int main(int argc, char** argv) {
    // First, before any thread exists: SIGINT and SIGTERM remove the run's temporaries (cli/output_paths.hpp).
    pe::cli::outputs::SignalCleanup::instance().install();
    if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
        print_usage(argc < 2 ? std::cerr : std::cout);
        return argc < 2 ? 2 : 0;
    }
    auto command = kCommands.find(argv[1]);
    if (command == kCommands.end()) {
        std::cerr << "popengine: unknown command '" << argv[1] << "'\n";
        print_usage(std::cerr);
        return 2;
    }
    try {
        return pe::exit_status_after_validation(command->second.first(argc, argv));
    } catch (const pe::InputError& error) {
        std::cerr << pe::printable(error.what()) << "\n";
        return 2;
    } catch (const pe::ResourceError& error) {
        std::cerr << "popengine: " << pe::printable(error.what()) << "\n";
        return 3;
    } catch (const std::bad_alloc&) {
        std::cerr << "popengine: out of memory: an allocation of " << failed_allocation_bytes.load()
                  << " bytes failed (std::bad_alloc); give smaller work or a machine with more memory\n";
        return 3;
    } catch (const pe::DeviceError& error) {
        std::cerr << "popengine: " << pe::printable(error.what()) << "\n";
        return 4;
    } catch (const std::exception& error) {
        std::cerr << "popengine: " << pe::printable(error.what()) << "\n";
        return 1;
    }
}
