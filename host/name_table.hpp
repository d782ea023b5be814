// Enum values and the names the command line and the result files spell them with: one table per enum gives
// both its parsing and its printing, so the two cannot drift apart.
#pragma once
#include <array>
#include <cstddef>
#include <string>
#include <string_view>
#include <utility>

#include "errors.hpp"

namespace pe {

template <typename Enum, std::size_t N>
using NameTable = std::array<std::pair<Enum, std::string_view>, N>;

// The value called `name`; for any other, InputError "unknown <what> '<name>' (expected a, b or c)".
template <typename Enum, std::size_t N>
Enum parse_name(const NameTable<Enum, N>& table, const std::string& name, std::string_view what) {
    std::string expected;
    for (std::size_t i = 0; i < N; ++i) {
        if (table[i].second == name) return table[i].first;
        expected += std::string(i == 0 ? "" : i + 1 == N ? " or " : ", ") + std::string(table[i].second);
    }
    throw InputError("unknown " + std::string(what) + " '" + name + "' (expected " + expected + ")");
}

// The name of `value`; "?" for a value outside the table.
template <typename Enum, std::size_t N>
std::string name_of(const NameTable<Enum, N>& table, Enum value) {
    for (const auto& [entry, name] : table)
        if (entry == value) return std::string(name);
    return "?";
}

}  // namespace pe
