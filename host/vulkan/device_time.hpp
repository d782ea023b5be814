// Device time from a submission's start and end timestamps: how much of it the queue was busy, where
// submissions may overlap (a breed's two halves on a GPU) and finish in either order.
#pragma once
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

namespace pe::vk {

// Ticks from stamps[0] to stamps[1] of a counter with `valid_bits` bits: modulo 2^valid_bits, so a counter that
// wrapped still gives the right difference.
std::uint64_t elapsed_ticks(const std::array<std::uint64_t, 2>& stamps, std::uint32_t valid_bits);

// add() returns the ticks of a submission's [start, end) that no recent one covered, so each counts once.
// Recent: the last kRecent disjoint stretches, more than the submissions in flight at once.
class BusyTicks {
public:
    std::uint64_t add(std::uint64_t start, std::uint64_t end);

private:
    static constexpr std::size_t kRecent = 8;
    std::vector<std::pair<std::uint64_t, std::uint64_t>> recent_;   // disjoint, by start
};

// The time some submission ran, submissions that overlapped counted once; except where the timestamps wrap
// (valid_bits < 64), whose stretches cannot be ordered: each is then counted whole.
class DeviceTime {
public:
    void add(const std::array<std::uint64_t, 2>& stamps, std::uint32_t valid_bits, double tick_ns);
    double seconds() const { return ns_ * 1e-9; }

private:
    double ns_ = 0;
    BusyTicks busy_;
};

}  // namespace pe::vk
