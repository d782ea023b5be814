#include "islands.hpp"

#include <algorithm>
#include <numeric>

#include "../errors.hpp"
#include "pairing.hpp"
#include "../name_table.hpp"

namespace pe::ga {

namespace {

constexpr NameTable<Topology, 3> kTopologies{{{Topology::none, "none"}, {Topology::ring, "ring"}, {Topology::fully_connected, "full"}}};
constexpr NameTable<Replacement, 2> kReplacements{{{Replacement::worst, "worst"}, {Replacement::random, "random"}}};

}  // namespace

Topology parse_topology(const std::string& name) { return parse_name(kTopologies, name, "topology"); }
std::string to_string(Topology topology) { return name_of(kTopologies, topology); }
Replacement parse_replacement(const std::string& name) { return parse_name(kReplacements, name, "replacement policy"); }
std::string to_string(Replacement replacement) { return name_of(kReplacements, replacement); }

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

namespace {

// The islands that send to `receiver`, nearest first: the ring's predecessor, or every other island.
std::vector<std::uint32_t> senders_of(const IslandConfig& config, std::uint32_t receiver, std::uint32_t total) {
    std::vector<std::uint32_t> senders;
    if (config.topology == Topology::ring) senders.push_back((receiver + total - 1) % total);
    else
        for (std::uint32_t i = 1; i < total; ++i) senders.push_back((receiver + total - i) % total);
    return senders;
}

// Positions in the receiver's best-first order where `arriving` migrants land.
std::vector<std::uint32_t> landing_places(const IslandConfig& config, const IslandView& to, std::uint32_t arriving,
                                          std::uint64_t seed, std::uint32_t generation) {
    const auto n = std::uint32_t(to.best_first.size());
    std::vector<std::uint32_t> places(arriving);
    if (config.replacement == Replacement::worst) {
        std::iota(places.begin(), places.end(), n - arriving);
        return places;
    }
    // Distinct positions past the receiver's best k, which it is sending away at the same step.
    std::vector<std::uint32_t> candidates(n - config.migrants);
    std::iota(candidates.begin(), candidates.end(), config.migrants);
    HostStream random(seed, 1, to.random_stream, kernel::stream_tag(generation, kernel::PURPOSE_PAIRING));
    for (std::uint32_t i = 0; i < arriving; ++i) {
        std::swap(candidates[i], candidates[i + random.below(std::uint32_t(candidates.size()) - i)]);
        places[i] = candidates[i];
    }
    return places;
}

}  // namespace

IslandStep plan_island_step(const IslandConfig& config, std::span<const IslandView> islands, std::uint32_t first_island,
                            std::uint32_t total_islands, std::uint64_t seed, std::uint32_t generation) {
    IslandStep step;
    if (config.neighbours() == 0 || total_islands < 2) return step;
    const std::uint32_t k = config.migrants;
    const auto local = [&](std::uint32_t island) { return island >= first_island && island - first_island < islands.size(); };
    for (std::uint32_t i = 0; i < islands.size(); ++i) {
        const std::uint32_t receiver = first_island + i;
        const IslandView& to = islands[i];
        const std::vector<std::uint32_t> senders = senders_of(config, receiver, total_islands);
        const std::vector<std::uint32_t> places = landing_places(config, to, k * std::uint32_t(senders.size()), seed, generation);
        for (std::uint32_t s = 0; s < senders.size(); ++s) {
            if (local(senders[s])) {
                const IslandView& from = islands[senders[s] - first_island];
                for (std::uint32_t j = 0; j < k; ++j) {
                    step.local.push_back({from.population, from.best_first[j], to.population, to.best_first[places[s * k + j]]});
                }
                continue;
            }
            IslandStep::Arrival arrival{senders[s], receiver, to.population, {}};
            for (std::uint32_t j = 0; j < k; ++j) arrival.chromosomes.push_back(to.best_first[places[s * k + j]]);
            step.arrivals.push_back(std::move(arrival));
        }
    }
    // A local island's links to receivers elsewhere: the receivers that count it among their senders.
    for (std::uint32_t receiver = 0; receiver < total_islands; ++receiver) {
        if (local(receiver)) continue;
        for (std::uint32_t sender : senders_of(config, receiver, total_islands)) {
            if (local(sender)) step.outgoing.push_back({sender, receiver});
        }
    }
    return step;
}

std::vector<Migration> plan_migrations(const IslandConfig& config, std::span<const IslandView> islands,
                                       std::uint64_t seed, std::uint32_t generation) {
    return plan_island_step(config, islands, 0, std::uint32_t(islands.size()), seed, generation).local;
}

}  // namespace pe::ga
