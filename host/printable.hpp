// Names and data quoted from a file, made safe for a terminal: a joint named "\033[2J" or a binary BVH's bytes
// must not clear the screen or retitle the window when inspect or an error message prints them.
#pragma once
#include <string>
#include <string_view>

namespace pe {

// `text` with control characters (C0 but newline and tab, DEL, C1) and bytes that are no UTF-8 written as \xNN;
// printable UTF-8 stays as it is.
inline std::string printable(std::string_view text) {
    static const char kHex[] = "0123456789abcdef";
    std::string out;
    auto escape = [&](unsigned char byte) { out += {'\\', 'x', kHex[byte >> 4], kHex[byte & 15]}; };
    for (std::size_t i = 0; i < text.size();) {
        const auto byte = static_cast<unsigned char>(text[i]);
        if (byte < 0x80) {
            if ((byte < 0x20 && byte != '\n' && byte != '\t') || byte == 0x7f) escape(byte);
            else out += char(byte);
            ++i;
            continue;
        }
        // A UTF-8 sequence: its length from the lead byte, then that many continuation bytes.
        const std::size_t length = byte >= 0xc2 && byte < 0xe0   ? 2
                                   : byte >= 0xe0 && byte < 0xf0 ? 3
                                   : byte >= 0xf0 && byte < 0xf5 ? 4
                                                                 : 0;
        bool valid = length > 0 && i + length <= text.size();
        for (std::size_t k = 1; valid && k < length; ++k)
            valid = (static_cast<unsigned char>(text[i + k]) & 0xc0) == 0x80;
        const bool c1_control = valid && byte == 0xc2 && static_cast<unsigned char>(text[i + 1]) < 0xa0;
        if (!valid || c1_control) {
            escape(byte);
            ++i;
            continue;
        }
        out.append(text.substr(i, length));
        i += length;
    }
    return out;
}

}  // namespace pe
