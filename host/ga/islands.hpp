// The island model: the populations of one problem (a setting, trial and cluster) split into islands that evolve
// apart and, every `period` generations, send their best chromosomes to their neighbours (pagmo2's archipelago,
// DEAP's migRing). The host picks who moves where; the genes move inside the backend (Backend::migrate).
#pragma once
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "../backend.hpp"

namespace pe::ga {

enum class Topology { none, ring, fully_connected };
Topology parse_topology(const std::string& name);
std::string to_string(Topology topology);

enum class Replacement { worst, random };   // which of a receiver's chromosomes the migrants replace
Replacement parse_replacement(const std::string& name);
std::string to_string(Replacement replacement);

struct IslandConfig {
    std::uint32_t islands = 1;                // per problem; 1: no islands
    Topology topology = Topology::ring;
    Replacement replacement = Replacement::worst;
    std::uint32_t period = 10;                // generations between migrations
    std::uint32_t migrants = 1;               // k: best chromosomes each island sends to each neighbour

    std::uint32_t neighbours() const;         // islands each island sends to (and receives from)
    // Throws InputError: period 0, k = 0, or more arriving migrants than half a population.
    void validate(std::uint32_t population) const;
};

// One island's chromosomes, best first (slots of its population).
struct IslandView {
    std::uint32_t population;
    std::span<const std::uint32_t> best_first;
    std::uint32_t random_stream;   // the island's stream, as in PopulationGaSettings
};

// One migration step of one problem's islands as this process sees it. Island i's best k go to each
// neighbour, where they replace the receiver's worst (or random chromosomes other than its best k).
// Deterministic in (seed, generation, population), so every process plans its side of every link alike.
struct IslandStep {
    std::vector<Migration> local;                                   // links within this process
    std::vector<std::pair<std::uint32_t, std::uint32_t>> outgoing;  // (local sender, remote receiver): global islands
    struct Arrival {
        std::uint32_t from_island;                                  // remote sender, global
        std::uint32_t to_island;                                    // local receiver, global
        std::uint32_t population;                                   // the receiver's population
        std::vector<std::uint32_t> chromosomes;                     // where its k migrants land
    };
    std::vector<Arrival> arrivals;
};

// `islands` are this process's islands of the problem, global indices first_island.. of total_islands.
IslandStep plan_island_step(const IslandConfig& config, std::span<const IslandView> islands, std::uint32_t first_island,
                            std::uint32_t total_islands, std::uint64_t seed, std::uint32_t generation);

// The single-process case: every link is local.
std::vector<Migration> plan_migrations(const IslandConfig& config, std::span<const IslandView> islands,
                                       std::uint64_t seed, std::uint32_t generation);

// Islands in other processes (MPI ranks). Island i of every problem lives on rank i / islands_per_rank; the GA
// sends the migrants of links that leave its rank and receives those that arrive.
struct MigrantPacket {
    std::uint32_t problem = 0;      // the same on every rank: run * clusters + cluster
    std::uint32_t from_island = 0;  // global island indices
    std::uint32_t to_island = 0;
    std::vector<float> genes;       // k chromosomes x G genes
    std::vector<float> costs;       // k
};

class MigrantExchange {
public:
    virtual ~MigrantExchange() = default;
    virtual std::uint32_t rank() const = 0;
    virtual std::uint32_t ranks() const = 0;
    // Sends every outgoing packet to the rank of its to_island and returns the `expected` packets addressed to
    // this rank, sorted by (problem, to_island, from_island). Throws ResourceError naming the rank it waited
    // for when a peer does not answer in time.
    virtual std::vector<MigrantPacket> exchange(std::uint32_t generation, std::uint32_t islands_per_rank,
                                                std::vector<MigrantPacket> outgoing, std::uint32_t expected) = 0;
};

}  // namespace pe::ga
