// Choosing parents among a population's survivors (Haupt & Haupt, the paper's [HH98]), on the host.
#pragma once
#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "../kernel_math.hpp"

namespace pe::ga {

enum class Pairing { top_bottom, random, rank_weighted, cost_weighted, tournament };
Pairing parse_pairing(const std::string& name);
std::string to_string(Pairing pairing);

// Words of one counter stream, drawn in order: the host's randomness is as reproducible as the kernels'.
class HostStream {
public:
    HostStream(std::uint64_t seed, std::uint32_t index, std::uint32_t population, std::uint32_t tag)
        : stream_(kernel::stream_begin({std::uint32_t(seed), std::uint32_t(seed >> 32)}, index, population, tag)) {}
    std::uint32_t word() {
        const std::uint32_t w = kernel::stream_word(stream_);
        stream_ = kernel::stream_advance(stream_);
        return w;
    }
    // Uniform in [0, n), n >= 1.
    std::uint32_t below(std::uint32_t n) { return std::uint32_t((std::uint64_t(word()) * n) >> 32); }
    float unit() { return kernel::philox_unit_float(word()); }

private:
    kernel::Stream stream_;
};

// The paper's rank weights: P_n = (Nk - n + 1) / sum_{i=1..Nk} i, n = 1 the best (Table 1: 0.4 0.3 0.2 0.1).
std::vector<double> rank_weights(std::uint32_t kept);
// Cost weights: P_n = (c_{Nk+1} - c_n) / sum_i (c_{Nk+1} - c_i), c_{Nk+1} the best discarded cost; uniform
// where every survivor costs the same as it.
std::vector<double> cost_weights(std::span<const float> kept_costs, float first_discarded_cost);

// `pairs` (father, mother) pairs of positions in the best-first survivor list (0 = the best); a pair's two
// parents always differ. kept_costs are the survivors' costs, best first.
std::vector<std::pair<std::uint32_t, std::uint32_t>> choose_pairs(Pairing pairing, std::span<const float> kept_costs,
                                                                   float first_discarded_cost, std::uint32_t pairs,
                                                                   std::uint32_t tournament_size, HostStream& random);

}  // namespace pe::ga
