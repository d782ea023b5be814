// Command-line flags from one table: each flag's type, range and default drive both the checks and --help.
#pragma once
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace pe::cli {

struct Flag {
    enum class Kind { integer, real, text, choice, toggle };
    enum class Ends { closed, open_min, open_max, open };   // which ends of [min, max] are left out
    std::string name;           // without the leading --
    Kind kind = Kind::text;
    std::string default_value;  // as typed on the command line; empty: no default
    std::string help;
    double min = 0;             // integer and real: the range, its ends included unless `ends` says otherwise
    double max = 0;
    std::vector<std::string> choices;
    Ends ends = Ends::closed;
};

// "[0, 1]", "(0, 1]": a flag's range as --help and the messages write it.
std::string range_text(const Flag& flag);

class Flags {
public:
    Flags(std::string command, std::string summary, std::vector<Flag> table);

    // Parses argv[first..]; throws InputError naming the flag and what was expected.
    void parse(int argc, char** argv, int first);
    bool help_requested() const { return help_; }
    std::string help() const;

    std::int64_t integer(const std::string& name) const;
    double real(const std::string& name) const;
    const std::string& text(const std::string& name) const;
    bool toggle(const std::string& name) const { return text(name) == "true"; }
    bool given(const std::string& name) const { return given_.count(name) != 0; }

private:
    const Flag& find(const std::string& name) const;
    void check(const Flag& flag, const std::string& value) const;

    std::string command_;
    std::string summary_;
    std::vector<Flag> table_;
    std::map<std::string, std::string> values_;
    std::map<std::string, bool> given_;
    bool help_ = false;
};

}  // namespace pe::cli
