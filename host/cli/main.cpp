// popengine's command line: one subcommand per job, each with a table of flags (cli/flags.hpp).
#include <exception>
#include <iostream>
#include <map>
#include <string>

#include "cli/commands.hpp"
#include "errors.hpp"
#include "vulkan/context.hpp"

namespace {

const std::map<std::string, std::pair<int (*)(int, char**), const char*>> kCommands = {
    {"devices", {pe::cli::run_devices, "list the Vulkan devices popengine sees, with the limits that matter"}},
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

int main(int argc, char** argv) {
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
        return command->second.first(argc, argv);
    } catch (const pe::InputError& error) {
        std::cerr << error.what() << "\n";
        return 2;
    } catch (const pe::ResourceError& error) {
        std::cerr << "popengine: " << error.what() << "\n";
        return 3;
    } catch (const pe::vk::Error& error) {
        std::cerr << "popengine: " << error.what() << "\n";
        return 4;
    } catch (const std::exception& error) {
        std::cerr << "popengine: " << error.what() << "\n";
        return 1;
    }
}
