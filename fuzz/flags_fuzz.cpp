// libFuzzer target for the command line: the input, split on whitespace into argv words, goes through the flag
// tables of `popengine ga` and `popengine ql`. Any words either parse or raise pe::InputError; anything else (a
// crash, a sanitizer report, another exception) is a finding.
//   ga: Flags::parse with the ga table, then ga_config_from, the config builder (validation included).
//   ql: its table and config builder live inside run_ql, so run_ql itself is called with --help first: every
//       flag is parsed and checked, then it prints the help and returns before any work. (Appended last, --help
//       was taken as the value of a fuzzed trailing text flag, `--checkpoint --help`, and the run went ahead and
//       wrote a file named --help.)
#include <cstddef>
#include <cstdint>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "cli/commands.hpp"
#include "cli/common_flags.hpp"
#include "cli/flags.hpp"
#include "cli/ga_output.hpp"
#include "errors.hpp"

namespace {

// A stream buffer that drops everything: the help text would otherwise flood the fuzzer's output.
class Discard : public std::streambuf {
protected:
    int overflow(int c) override { return c; }
};

void parse_ga(std::vector<char*>& argv) {
    pe::cli::Flags flags("ga", "fuzzed", pe::cli::join_flags(pe::cli::ga_config_flags(), pe::cli::reference_flags(),
                                                             pe::cli::backend_flags()));
    flags.parse(int(argv.size()), argv.data(), 2);
    pe::cli::ga_config_from(flags);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    // The first byte picks the command; the rest are the words.
    if (size == 0) return 0;
    const bool ga = data[0] % 2 == 0;
    std::istringstream text(std::string(reinterpret_cast<const char*>(data) + 1, size - 1));
    std::vector<std::string> words = {"popengine", ga ? "ga" : "ql"};
    if (!ga) words.push_back("--help");
    for (std::string word; text >> word;) words.push_back(word);
    std::vector<char*> argv;
    for (std::string& word : words) argv.push_back(word.data());

    static Discard discard;
    std::streambuf* const console = std::cout.rdbuf(&discard);
    try {
        if (ga) {
            parse_ga(argv);
        } else {
            pe::cli::run_ql(int(argv.size()), argv.data());
        }
    } catch (const pe::InputError&) {
        // The expected answer to a bad command line.
    }
    std::cout.rdbuf(console);
    return 0;
}
