#include "ga/rank_sort.hpp"

#include <algorithm>
#include <array>
#include <utility>
#include <vector>

namespace pe::ga {

// A least-significant-digit radix sort by bytes, skipping the bytes every key shares (a slot's high bytes, most
// of a cost's exponent): a few passes over the keys where std::sort takes log2(n). Short runs are std::sort's.
void radix_sort(std::uint64_t* first, std::uint64_t* last) {
    const auto count = std::size_t(last - first);
    if (count < 1024) {
        std::sort(first, last);
        return;
    }
    constexpr int kBytes = 8;
    std::vector<std::array<std::uint32_t, 256>> histograms(kBytes, std::array<std::uint32_t, 256>{});
    for (const std::uint64_t* key = first; key != last; ++key)
        for (int b = 0; b < kBytes; ++b) ++histograms[b][(*key >> (8 * b)) & 0xFF];
    std::vector<std::uint64_t> scratch(count);
    std::uint64_t* from = first;
    std::uint64_t* to = scratch.data();
    for (int b = 0; b < kBytes; ++b) {
        std::array<std::uint32_t, 256>& offsets = histograms[b];
        if (offsets[(*from >> (8 * b)) & 0xFF] == count) continue;   // every key has this byte
        std::uint32_t sum = 0;
        for (std::uint32_t& offset : offsets) sum += std::exchange(offset, sum);
        for (std::size_t i = 0; i < count; ++i) to[offsets[(from[i] >> (8 * b)) & 0xFF]++] = from[i];
        std::swap(from, to);
    }
    if (from != first) std::copy(from, from + count, first);
}

}  // namespace pe::ga
