#include "flags.hpp"

#include <charconv>
#include <cmath>
#include <sstream>

#include "../errors.hpp"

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

// Digits, or a whole number in the form --help prints ranges in (1e8, 1e+08, 2.5e3, 9.2e+18), read exactly:
// the digits and the exponent are combined as text, so no double rounds the number on the way.
bool parse_integer(const std::string& text, std::int64_t& value) {
    const char* end = text.data() + text.size();
    auto [ptr, error] = std::from_chars(text.data(), end, value);
    if (error == std::errc() && ptr == end) return true;
    const std::size_t e = text.find_first_of("eE");
    const std::string mantissa = text.substr(0, e);
    const bool negative = !mantissa.empty() && mantissa[0] == '-';
    std::string digits = mantissa.substr(negative ? 1 : 0);
    const std::size_t point = digits.find('.');
    long exponent = 0;
    if (e != std::string::npos) {
        const char* first = text.data() + e + 1;
        if (*first == '+') ++first;
        auto [exponent_end, exponent_error] = std::from_chars(first, end, exponent);
        if (exponent_error != std::errc() || exponent_end != end || first == end) return false;
    }
    if (point != std::string::npos) {
        exponent -= long(digits.size() - point - 1);
        digits.erase(point, 1);
    }
    if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos || exponent > 19) return false;
    for (; exponent < 0; ++exponent) {   // trailing zeros after the point or taken by a negative exponent
        if (digits.empty() || digits.back() != '0') return false;
        digits.pop_back();
    }
    digits.append(std::size_t(exponent), '0');
    if (digits.empty()) digits.push_back('0');
    if (negative) digits.insert(digits.begin(), '-');
    auto [digits_end, digits_error] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    return digits_error == std::errc() && digits_end == digits.data() + digits.size();
}

bool low_open(const Flag& flag) { return flag.ends == Flag::Ends::open_min || flag.ends == Flag::Ends::open; }
bool high_open(const Flag& flag) { return flag.ends == Flag::Ends::open_max || flag.ends == Flag::Ends::open; }

// An integer flag's value is compared as an integer: a double would round 9200000000000000001 down to 9.2e18.
template <typename Number>
bool in_range(const Flag& flag, Number value) {
    const auto min = Number(flag.min), max = Number(flag.max);
    return (low_open(flag) ? value > min : value >= min) && (high_open(flag) ? value < max : value <= max);
}

}  // namespace

std::string range_text(const Flag& flag) {
    std::string text(low_open(flag) ? "(" : "[");
    text += format_bound(flag.min);
    text += ", ";
    text += format_bound(flag.max);
    text += high_open(flag) ? ")" : "]";
    return text;
}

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
            double real = 0;
            const bool whole = parse_real(value, real) && real == std::floor(real);   // beyond any int64
            if (!parse_integer(value, v) && !whole) throw InputError(where + "expects an integer, got '" + value + "'");
            if (!parse_integer(value, v) || !in_range(flag, v))
                throw InputError(where + "must be in " + range_text(flag) + ", got " + value);
            break;
        }
        case Flag::Kind::real: {
            double v = 0;
            if (!parse_real(value, v)) throw InputError(where + "expects a number, got '" + value + "'");
            if (!in_range(flag, v)) throw InputError(where + "must be in " + range_text(flag) + ", got " + value);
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
                out << " N  in " << range_text(flag);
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
