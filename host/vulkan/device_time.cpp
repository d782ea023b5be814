#include "device_time.hpp"

#include <algorithm>

namespace pe::vk {

std::uint64_t elapsed_ticks(const std::array<std::uint64_t, 2>& stamps, std::uint32_t valid_bits) {
    const std::uint64_t mask = valid_bits >= 64 ? ~std::uint64_t(0) : (std::uint64_t(1) << valid_bits) - 1;
    return (stamps[1] - stamps[0]) & mask;
}

std::uint64_t BusyTicks::add(std::uint64_t start, std::uint64_t end) {
    if (end <= start) return 0;
    std::uint64_t covered = 0;
    for (auto [first, last] : recent_) {
        if (first < end && start < last) covered += std::min(end, last) - std::max(start, first);
    }
    // Merged into the disjoint, start-ordered list in place (no allocation once it holds kRecent + 1); the
    // latest few kept.
    recent_.insert(std::upper_bound(recent_.begin(), recent_.end(), std::pair(start, end)), {start, end});
    std::size_t kept = 0;
    for (std::size_t i = 1; i < recent_.size(); ++i) {
        if (recent_[i].first <= recent_[kept].second) {
            recent_[kept].second = std::max(recent_[kept].second, recent_[i].second);
        } else {
            recent_[++kept] = recent_[i];
        }
    }
    recent_.resize(kept + 1);
    if (recent_.size() > kRecent) recent_.erase(recent_.begin(), recent_.end() - kRecent);
    return end - start - covered;
}

void DeviceTime::add(const std::array<std::uint64_t, 2>& stamps, std::uint32_t valid_bits, double tick_ns) {
    const std::uint64_t ticks = valid_bits < 64 ? elapsed_ticks(stamps, valid_bits) : busy_.add(stamps[0], stamps[1]);
    ns_ += static_cast<double>(ticks) * tick_ns;
}

}  // namespace pe::vk
