#include "ga/islands.hpp"

#include <algorithm>
#include <numeric>

#include "errors.hpp"
#include "ga/pairing.hpp"

namespace pe::ga {

Topology parse_topology(const std::string& name) {
    if (name == "none") return Topology::none;
    if (name == "ring") return Topology::ring;
    if (name == "full") return Topology::fully_connected;
    throw InputError("unknown topology '" + name + "' (expected none, ring or full)");
}

std::string to_string(Topology topology) {
    switch (topology) {
        case Topology::none: return "none";
        case Topology::ring: return "ring";
        case Topology::fully_connected: return "full";
    }
    return "?";
}

Replacement parse_replacement(const std::string& name) {
    if (name == "worst") return Replacement::worst;
    if (name == "random") return Replacement::random;
    throw InputError("unknown replacement policy '" + name + "' (expected worst or random)");
}

std::string to_string(Replacement replacement) { return replacement == Replacement::worst ? "worst" : "random"; }

std::uint32_t IslandConfig::neighbours() const {
    if (islands < 2) return 0;
    switch (topology) {
        case Topology::none: return 0;
        case Topology::ring: return 1;
        case Topology::fully_connected: return islands - 1;
    }
    return 0;
}

void IslandConfig::validate(std::uint32_t population) const {
    if (islands < 1) throw InputError("islands: at least 1 island per problem");
    if (period < 1) throw InputError("islands: the migration period must be at least 1 generation");
    if (migrants < 1) throw InputError("islands: at least 1 migrant per neighbour");
    if (std::uint64_t(migrants) * std::max(1u, neighbours()) > population / 2) {
        throw InputError("islands: " + std::to_string(migrants) + " migrants from each of " +
                         std::to_string(std::max(1u, neighbours())) + " neighbours exceed half a population of " +
                         std::to_string(population));
    }
}

std::vector<Migration> plan_migrations(const IslandConfig& config, std::span<const IslandView> islands,
                                       std::uint64_t seed, std::uint32_t generation) {
    std::vector<Migration> migrations;
    const auto count = std::uint32_t(islands.size());
    if (config.neighbours() == 0 || count < 2) return migrations;
    const std::uint32_t k = config.migrants;
    for (std::uint32_t receiver = 0; receiver < count; ++receiver) {
        const IslandView& to = islands[receiver];
        const auto n = std::uint32_t(to.best_first.size());
        // The senders, nearest first: the ring's predecessor, or every other island.
        std::vector<std::uint32_t> senders;
        if (config.topology == Topology::ring) senders.push_back((receiver + count - 1) % count);
        else
            for (std::uint32_t i = 1; i < count; ++i) senders.push_back((receiver + count - i) % count);
        const std::uint32_t arriving = k * std::uint32_t(senders.size());
        // Where the migrants land: positions in the receiver's best-first order.
        std::vector<std::uint32_t> places(arriving);
        if (config.replacement == Replacement::worst) {
            std::iota(places.begin(), places.end(), n - arriving);
        } else {
            // Distinct positions past the receiver's best k, which it is sending away at the same step.
            std::vector<std::uint32_t> candidates(n - k);
            std::iota(candidates.begin(), candidates.end(), k);
            HostStream random(seed, 1, to.population, kernel::stream_tag(generation, kernel::PURPOSE_PAIRING));
            for (std::uint32_t i = 0; i < arriving; ++i) {
                std::swap(candidates[i], candidates[i + random.below(std::uint32_t(candidates.size()) - i)]);
                places[i] = candidates[i];
            }
        }
        for (std::uint32_t s = 0; s < senders.size(); ++s) {
            const IslandView& from = islands[senders[s]];
            for (std::uint32_t j = 0; j < k; ++j) {
                migrations.push_back({from.population, from.best_first[j], to.population, to.best_first[places[s * k + j]]});
            }
        }
    }
    return migrations;
}

}  // namespace pe::ga
