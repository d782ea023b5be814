// Result files as JSON, through nlohmann-json: keys in the order written, numbers that read back exactly
// (nlohmann writes a double in the shortest form that parses to the same double), non-finite numbers as null.
#pragma once
#include <array>
#include <charconv>
#include <cmath>
#include <ostream>
#include <vector>

#include <nlohmann/json.hpp>

namespace pe::cli {

using Json = nlohmann::ordered_json;

// A float as the double of its shortest decimal form (1.2f -> 1.2, not 1.2000000476837158): written by nlohmann
// as that decimal, which a reader turns back into the same float.
inline double exact_float(float value) {
    if (!std::isfinite(value)) return double(value);
    std::array<char, 32> text;
    const auto written = std::to_chars(text.data(), text.data() + text.size(), value);
    double shortest = 0;
    std::from_chars(text.data(), written.ptr, shortest);
    return shortest;
}

inline Json exact_floats(const std::vector<float>& values) {
    Json array = Json::array();
    for (float value : values) array.push_back(exact_float(value));
    return array;
}

// Indented by two spaces, ending with a newline; bytes that are no UTF-8 (a binary file's name or joint) are
// written as U+FFFD rather than failing the whole file.
inline void write_json(std::ostream& out, const Json& json) {
    out << json.dump(2, ' ', false, Json::error_handler_t::replace) << '\n';
}

}  // namespace pe::cli
