// popengine_mpi_exchange_check: MpiExchange across real ranks, run by ctest under mpirun (tests/CMakeLists.txt).
//   exchange  every island sends a packet to every other island of 3 problems (2 islands a rank) at 10 migration
//             steps; each rank checks that it received exactly the packets addressed to it, bit for bit and in
//             order, and prints a digest of them (the same in every run).
//   dead      every rank but 0 leaves without sending; rank 0 must fail with the exchange's ResourceError within
//             its timeout (POPENGINE_MPI_TIMEOUT_S) instead of waiting forever.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <limits>
#include <string>
#include <tuple>
#include <vector>

#include "errors.hpp"
#include "mpi/mpi_exchange.hpp"

namespace {

using pe::ga::MigrantPacket;

constexpr std::uint32_t kProblems = 3;
constexpr std::uint32_t kIslandsPerRank = 2;
constexpr std::uint32_t kGenes = 6;

// The packet island `from` sends to island `to`: 1 to 3 chromosomes whose values name the link and the step,
// with a negative zero and a denormal, which must arrive as the same bits.
MigrantPacket make_packet(std::uint32_t generation, std::uint32_t problem, std::uint32_t from, std::uint32_t to) {
    MigrantPacket packet{problem, from, to, {}, {}};
    const std::uint32_t chromosomes = 1 + (from + to) % 3;
    for (std::uint32_t i = 0; i < chromosomes * kGenes; ++i) {
        packet.genes.push_back(float(problem * 1000 + from * 100 + to * 10 + i) * 0.125f + float(generation));
    }
    packet.genes[0] = -0.0f;
    packet.genes[1] = std::numeric_limits<float>::denorm_min();
    for (std::uint32_t c = 0; c < chromosomes; ++c) packet.costs.push_back(float(generation + c) / 3.0f);
    return packet;
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

// FNV-1a over the packets' fields and float bits.
void digest(std::uint64_t& hash, const MigrantPacket& packet) {
    auto mix = [&](const void* data, std::size_t bytes) {
        for (std::size_t i = 0; i < bytes; ++i) {
            hash = (hash ^ static_cast<const unsigned char*>(data)[i]) * 0x100000001b3ull;
        }
    };
    mix(&packet.problem, 4);
    mix(&packet.from_island, 4);
    mix(&packet.to_island, 4);
    mix(packet.genes.data(), packet.genes.size() * sizeof(float));
    mix(packet.costs.data(), packet.costs.size() * sizeof(float));
}

int check_exchange(pe::mpi::MpiExchange& exchange) {
    const std::uint32_t rank = exchange.rank();
    const std::uint32_t islands = kIslandsPerRank * exchange.ranks();
    auto on_this_rank = [&](std::uint32_t island) { return island / kIslandsPerRank == rank; };
    std::uint64_t hash = 0xcbf29ce484222325ull;
    for (std::uint32_t generation = 0; generation < 50; generation += 5) {
        std::vector<MigrantPacket> outgoing;
        std::vector<MigrantPacket> wanted;   // sorted by (problem, to_island, from_island), as exchange returns them
        for (std::uint32_t problem = 0; problem < kProblems; ++problem) {
            for (std::uint32_t to = 0; to < islands; ++to) {
                for (std::uint32_t from = 0; from < islands; ++from) {
                    if (from == to) continue;
                    if (on_this_rank(from)) outgoing.push_back(make_packet(generation, problem, from, to));
                    if (on_this_rank(to)) wanted.push_back(make_packet(generation, problem, from, to));
                }
            }
        }
        // Sent in reverse, so the order received is the exchange's sorting, not the senders' order.
        std::reverse(outgoing.begin(), outgoing.end());
        const std::vector<MigrantPacket> got =
            exchange.exchange(generation, kIslandsPerRank, std::move(outgoing), std::uint32_t(wanted.size()));
        for (std::size_t i = 0; i < wanted.size(); ++i) {
            const MigrantPacket& a = got[i];
            const MigrantPacket& b = wanted[i];
            if (std::tie(a.problem, a.from_island, a.to_island) != std::tie(b.problem, b.from_island, b.to_island) ||
                !same_bits(a.genes, b.genes) || !same_bits(a.costs, b.costs)) {
                std::cerr << "rank " << rank << ": generation " << generation << ": packet " << i << " is problem "
                          << a.problem << " " << a.from_island << " -> " << a.to_island << ", expected problem "
                          << b.problem << " " << b.from_island << " -> " << b.to_island << " with its genes\n";
                return 1;
            }
            digest(hash, a);
        }
    }
    char line[64];
    std::snprintf(line, sizeof line, "rank %u digest %016llx\n", rank, static_cast<unsigned long long>(hash));
    std::cout << line;
    return 0;
}

int check_dead_rank(pe::mpi::MpiExchange& exchange) {
    if (exchange.rank() != 0) return 0;   // leaves: finalises and exits 0 without a word to rank 0
    // Rank 0 expects one packet from island 2 (rank 1) and must give up after the timeout.
    exchange.exchange(10, 2, {}, 1);
    std::cerr << "rank 0: the exchange returned although rank 1 sent nothing\n";
    return 1;
}

}  // namespace

int main(int argc, char** argv) {
    const std::string mode = argc == 2 ? argv[1] : "";
    if (mode != "exchange" && mode != "dead") {
        std::cerr << "usage: mpirun -np 2 popengine_mpi_exchange_check exchange|dead\n";
        return 2;
    }
    try {
        pe::mpi::MpiExchange exchange;
        if (exchange.ranks() < 2) {
            std::cerr << "popengine_mpi_exchange_check: run it under mpirun with 2 or more ranks\n";
            return 2;
        }
        return mode == "exchange" ? check_exchange(exchange) : check_dead_rank(exchange);
    } catch (const pe::ResourceError& error) {
        // As popengine's main reports it, with its exit code for a resource that failed.
        std::cerr << "popengine_mpi_exchange_check: " << error.what() << "\n";
        return 3;
    }
}
