#include "pairing.hpp"

#include <algorithm>

#include "../name_table.hpp"

namespace pe::ga {
namespace {

// Index of the first cumulative weight above u: a draw from the weights.
std::uint32_t draw(const std::vector<double>& cumulative, double u) {
    auto found = std::upper_bound(cumulative.begin(), cumulative.end(), u * cumulative.back());
    return std::uint32_t(std::min<std::ptrdiff_t>(found - cumulative.begin(), std::ptrdiff_t(cumulative.size()) - 1));
}

std::vector<double> running_sum(const std::vector<double>& weights) {
    std::vector<double> cumulative(weights.size());
    double sum = 0;
    for (std::size_t i = 0; i < weights.size(); ++i) cumulative[i] = sum += weights[i];
    return cumulative;
}

// Draws the mother again until she differs from the father; a handful of tries, then the next survivor.
template <typename Draw>
std::pair<std::uint32_t, std::uint32_t> distinct_pair(Draw draw_one, std::uint32_t kept) {
    const std::uint32_t father = draw_one();
    for (int attempt = 0; attempt < 8; ++attempt) {
        const std::uint32_t mother = draw_one();
        if (mother != father) return {father, mother};
    }
    return {father, (father + 1) % kept};
}

constexpr NameTable<Pairing, 5> kPairings{{{Pairing::top_bottom, "top-bottom"},
                                           {Pairing::random, "random"},
                                           {Pairing::rank_weighted, "rank-weighted"},
                                           {Pairing::cost_weighted, "cost-weighted"},
                                           {Pairing::tournament, "tournament"}}};

}  // namespace

Pairing parse_pairing(const std::string& name) { return parse_name(kPairings, name, "pairing"); }
std::string to_string(Pairing pairing) { return name_of(kPairings, pairing); }

std::vector<double> rank_weights(std::uint32_t kept) {
    std::vector<double> weights(kept);
    const double sum = double(kept) * (kept + 1) / 2.0;
    for (std::uint32_t n = 1; n <= kept; ++n) weights[n - 1] = (kept - n + 1) / sum;
    return weights;
}

std::vector<double> cost_weights(std::span<const float> kept_costs, float first_discarded_cost) {
    std::vector<double> weights(kept_costs.size());
    double sum = 0;
    for (std::size_t i = 0; i < kept_costs.size(); ++i) sum += weights[i] = double(first_discarded_cost) - kept_costs[i];
    if (!(sum > 0)) return std::vector<double>(kept_costs.size(), 1.0 / double(kept_costs.size()));
    for (double& w : weights) w /= sum;
    return weights;
}

std::vector<std::pair<std::uint32_t, std::uint32_t>> choose_pairs(Pairing pairing, std::span<const float> kept_costs,
                                                                   float first_discarded_cost, std::uint32_t pairs,
                                                                   std::uint32_t tournament_size, HostStream& random) {
    const auto kept = std::uint32_t(kept_costs.size());
    std::vector<std::pair<std::uint32_t, std::uint32_t>> chosen;
    chosen.reserve(pairs);
    switch (pairing) {
        case Pairing::top_bottom:
            for (std::uint32_t i = 0; i < pairs; ++i) chosen.push_back({(2 * i) % kept, (2 * i + 1) % kept});
            break;
        case Pairing::random:
            for (std::uint32_t i = 0; i < pairs; ++i) chosen.push_back(distinct_pair([&] { return random.below(kept); }, kept));
            break;
        case Pairing::rank_weighted:
        case Pairing::cost_weighted: {
            const std::vector<double> cumulative = running_sum(
                pairing == Pairing::rank_weighted ? rank_weights(kept) : cost_weights(kept_costs, first_discarded_cost));
            for (std::uint32_t i = 0; i < pairs; ++i) {
                chosen.push_back(distinct_pair([&] { return draw(cumulative, random.unit()); }, kept));
            }
            break;
        }
        case Pairing::tournament: {
            // Positions are ranks, so the best of the drawn is the smallest position.
            auto winner = [&] {
                std::uint32_t best = random.below(kept);
                for (std::uint32_t k = 1; k < tournament_size; ++k) best = std::min(best, random.below(kept));
                return best;
            };
            for (std::uint32_t i = 0; i < pairs; ++i) chosen.push_back(distinct_pair(winner, kept));
            break;
        }
    }
    return chosen;
}

}  // namespace pe::ga
