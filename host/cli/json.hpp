// A small streaming JSON writer for result files: objects, arrays, strings and numbers, with commas placed
// for the caller.
#pragma once
#include <cmath>
#include <cstdint>
#include <ostream>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace pe::cli {

class JsonWriter {
public:
    explicit JsonWriter(std::ostream& out) : out_(out) {}

    JsonWriter& begin_object() { return open('{'); }
    JsonWriter& end_object() { return close('}'); }
    JsonWriter& begin_array() { return open('['); }
    JsonWriter& end_array() { return close(']'); }

    JsonWriter& key(std::string_view name) {
        separate();
        write_string(name);
        out_ << ": ";
        after_key_ = true;
        return *this;
    }
    JsonWriter& value(std::string_view text) {
        separate();
        write_string(text);
        return *this;
    }
    JsonWriter& value(const char* text) { return value(std::string_view(text)); }
    JsonWriter& value(bool b) {
        separate();
        out_ << (b ? "true" : "false");
        return *this;
    }
    JsonWriter& value(const std::string& text) { return value(std::string_view(text)); }
    template <typename Number>
        requires std::is_arithmetic_v<Number>
    JsonWriter& value(Number number) {
        separate();
        if constexpr (std::is_floating_point_v<Number>) {
            if (!std::isfinite(number)) {
                out_ << "null";
                return *this;
            }
        }
        out_ << number;
        return *this;
    }
    template <typename Number>
    JsonWriter& array(const std::vector<Number>& numbers) {
        begin_array();
        for (const Number& n : numbers) value(n);
        return end_array();
    }
    template <typename T>
    JsonWriter& field(std::string_view name, const T& v) {
        key(name);
        if constexpr (requires { v.begin(); v.end(); } && !std::is_convertible_v<T, std::string_view>) {
            return array(v);
        } else {
            return value(v);
        }
    }

private:
    JsonWriter& open(char bracket) {
        separate();
        out_ << bracket;
        first_.push_back(true);
        return *this;
    }
    JsonWriter& close(char bracket) {
        first_.pop_back();
        out_ << bracket;
        if (first_.empty()) out_ << '\n';
        return *this;
    }
    void separate() {
        if (after_key_) {
            after_key_ = false;
            return;
        }
        if (!first_.empty()) {
            if (!first_.back()) out_ << ", ";
            first_.back() = false;
        }
    }
    void write_string(std::string_view text) {
        out_ << '"';
        for (char c : text) {
            switch (c) {
                case '"': out_ << "\\\""; break;
                case '\\': out_ << "\\\\"; break;
                case '\n': out_ << "\\n"; break;
                case '\t': out_ << "\\t"; break;
                default:
                    if (static_cast<unsigned char>(c) < 0x20) {
                        const char* hex = "0123456789abcdef";
                        out_ << "\\u00" << hex[(c >> 4) & 0xf] << hex[c & 0xf];
                    } else {
                        out_ << c;
                    }
            }
        }
        out_ << '"';
    }

    std::ostream& out_;
    std::vector<bool> first_;
    bool after_key_ = false;
};

}  // namespace pe::cli
