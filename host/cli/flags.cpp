#include "cli/flags.hpp"

#include <charconv>
#include <cmath>
#include <sstream>

#include "errors.hpp"

namespace pe::cli {
namespace {

std::string format_bound(double value) {
    std::ostringstream out;
    out << value;
    return out.str();
}

bool parse_real(const std::string& text, double& value) {
    const char* end = text.data() + text.size();
    auto [ptr, error] = std::from_chars(text.data(), end, value);
    return error == std::errc() && ptr == end && std::isfinite(value);
}

// Digits, or a whole number in the form --help prints ranges in (1e8, 1e+08, 2.5e3): a double holds every
// integer up to 2^53 exactly, so up to there the written number and the parsed one are the same.
bool parse_integer(const std::string& text, std::int64_t& value) {
    const char* end = text.data() + text.size();
    auto [ptr, error] = std::from_chars(text.data(), end, value);
    if (error == std::errc() && ptr == end) return true;
    constexpr double kExactLimit = 9007199254740992.0;   // 2^53
    double real = 0;
    if (!parse_real(text, real) || real != std::floor(real) || std::fabs(real) > kExactLimit) return false;
    value = std::int64_t(real);
    return true;
}

}  // namespace

Flags::Flags(std::string command, std::string summary, std::vector<Flag> table)
    : command_(std::move(command)), summary_(std::move(summary)), table_(std::move(table)) {
    for (const Flag& flag : table_) {
        if (flag.kind == Flag::Kind::toggle) values_[flag.name] = "false";
        else if (!flag.default_value.empty()) values_[flag.name] = flag.default_value;
    }
}

const Flag& Flags::find(const std::string& name) const {
    for (const Flag& flag : table_) {
        if (flag.name == name) return flag;
    }
    throw InputError("popengine " + command_ + ": unknown flag --" + name + " (see --help)");
}

void Flags::check(const Flag& flag, const std::string& value) const {
    const std::string where = "popengine " + command_ + ": --" + flag.name + " ";
    switch (flag.kind) {
        case Flag::Kind::integer: {
            std::int64_t v = 0;
            if (!parse_integer(value, v)) {
                double real = 0;
                const bool whole = parse_real(value, real) && real == std::floor(real);   // so above 2^53
                throw InputError(where + (whole ? "above 2^53 takes digits, not an exponent" : "expects an integer") +
                                 ", got '" + value + "'");
            }
            if (v < flag.min || v > flag.max) {
                throw InputError(where + "must be in [" + format_bound(flag.min) + ", " + format_bound(flag.max) +
                                 "], got " + value);
            }
            break;
        }
        case Flag::Kind::real: {
            double v = 0;
            if (!parse_real(value, v)) throw InputError(where + "expects a number, got '" + value + "'");
            if (v < flag.min || v > flag.max) {
                throw InputError(where + "must be in [" + format_bound(flag.min) + ", " + format_bound(flag.max) +
                                 "], got " + value);
            }
            break;
        }
        case Flag::Kind::choice: {
            bool known = false;
            std::string list;
            for (const std::string& choice : flag.choices) {
                known = known || choice == value;
                list += (list.empty() ? "" : ", ") + choice;
            }
            if (!known) throw InputError(where + "must be one of " + list + ", got '" + value + "'");
            break;
        }
        case Flag::Kind::text:
            if (value.empty()) throw InputError(where + "expects a value");
            break;
        case Flag::Kind::toggle: break;
    }
}

void Flags::parse(int argc, char** argv, int first) {
    for (int i = first; i < argc; ++i) {
        std::string arg = argv[i];
        if (arg == "--help" || arg == "-h") {
            help_ = true;
            continue;
        }
        if (arg.rfind("--", 0) != 0) throw InputError("popengine " + command_ + ": unexpected argument '" + arg + "'");
        std::string name = arg.substr(2);
        std::string value;
        bool inline_value = false;
        if (auto eq = name.find('='); eq != std::string::npos) {
            value = name.substr(eq + 1);
            name = name.substr(0, eq);
            inline_value = true;
        }
        const Flag& flag = find(name);
        if (flag.kind == Flag::Kind::toggle) {
            if (inline_value) throw InputError("popengine " + command_ + ": --" + name + " takes no value");
            value = "true";
        } else if (!inline_value) {
            if (i + 1 >= argc) throw InputError("popengine " + command_ + ": --" + name + " needs a value");
            value = argv[++i];
        }
        check(flag, value);
        values_[name] = value;
        given_[name] = true;
    }
}

std::string Flags::help() const {
    std::ostringstream out;
    out << "usage: popengine " << command_ << " [flags]\n" << summary_ << "\n\nflags:\n";
    for (const Flag& flag : table_) {
        out << "  --" << flag.name;
        switch (flag.kind) {
            case Flag::Kind::integer:
            case Flag::Kind::real:
                out << " N  in [" << format_bound(flag.min) << ", " << format_bound(flag.max) << "]";
                break;
            case Flag::Kind::choice: {
                out << " {";
                for (std::size_t c = 0; c < flag.choices.size(); ++c) out << (c ? "|" : "") << flag.choices[c];
                out << "}";
                break;
            }
            case Flag::Kind::text: out << " TEXT"; break;
            case Flag::Kind::toggle: break;
        }
        out << "\n      " << flag.help;
        if (!flag.default_value.empty()) out << " (default " << flag.default_value << ")";
        out << "\n";
    }
    return out.str();
}

std::int64_t Flags::integer(const std::string& name) const {
    std::int64_t v = 0;
    parse_integer(text(name), v);
    return v;
}

double Flags::real(const std::string& name) const {
    double v = 0;
    parse_real(text(name), v);
    return v;
}

const std::string& Flags::text(const std::string& name) const {
    find(name);
    auto found = values_.find(name);
    if (found == values_.end()) throw InputError("popengine " + command_ + ": --" + name + " is required");
    return found->second;
}

}  // namespace pe::cli
