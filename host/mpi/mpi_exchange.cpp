#include "mpi_exchange.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <tuple>

#include "../errors.hpp"

namespace pe::mpi {

namespace {

// MPI guarantees tags up to 32767; steps are `period` generations apart and messages between two ranks do not
// overtake each other, so the generation modulo this only has to tell neighbouring steps apart.
constexpr std::uint32_t kTagLimit = 32768;

std::chrono::duration<double> timeout_from_environment(std::chrono::duration<double> fallback) {
    const char* text = std::getenv("POPENGINE_MPI_TIMEOUT_S");
    if (text == nullptr) return fallback;
    char* end = nullptr;
    const double seconds = std::strtod(text, &end);
    if (end == text || *end != '\0' || !std::isfinite(seconds) || seconds <= 0.0) {
        throw InputError("POPENGINE_MPI_TIMEOUT_S must be a number of seconds > 0, got '" + std::string(text) + "'");
    }
    return std::chrono::duration<double>(seconds);
}

std::string seconds_text(std::chrono::duration<double> duration) {
    std::ostringstream text;
    text << duration.count() << " s";
    return text.str();
}

std::uint32_t float_bits(float value) {
    std::uint32_t bits;
    std::memcpy(&bits, &value, sizeof bits);
    return bits;
}

float bits_float(std::uint32_t bits) {
    float value;
    std::memcpy(&value, &bits, sizeof value);
    return value;
}

// A packet in a message: problem, from_island, to_island, genes, costs, the genes' bits, the costs' bits. Floats
// travel as their bits, so migrants arrive exactly as they left.
void pack(const ga::MigrantPacket& packet, std::vector<std::uint32_t>& words) {
    words.insert(words.end(), {packet.problem, packet.from_island, packet.to_island,
                               std::uint32_t(packet.genes.size()), std::uint32_t(packet.costs.size())});
    for (float gene : packet.genes) words.push_back(float_bits(gene));
    for (float cost : packet.costs) words.push_back(float_bits(cost));
}

void unpack(const std::vector<std::uint32_t>& words, std::uint32_t source, std::vector<ga::MigrantPacket>& into) {
    std::size_t at = 0;
    auto take = [&](std::size_t count) {
        if (words.size() - at < count) {
            throw std::runtime_error("a malformed migrant message from rank " + std::to_string(source));
        }
        const std::size_t first = at;
        at += count;
        return words.begin() + std::ptrdiff_t(first);
    };
    const std::uint32_t packets = *take(1);
    for (std::uint32_t p = 0; p < packets; ++p) {
        const auto header = take(5);
        ga::MigrantPacket& packet = into.emplace_back();
        packet.problem = header[0];
        packet.from_island = header[1];
        packet.to_island = header[2];
        const auto genes = take(header[3]);
        std::transform(genes, genes + header[3], std::back_inserter(packet.genes), bits_float);
        const auto costs = take(header[4]);
        std::transform(costs, costs + header[4], std::back_inserter(packet.costs), bits_float);
    }
}

}  // namespace

MpiExchange::MpiExchange(std::chrono::duration<double> timeout) : timeout_(timeout_from_environment(timeout)) {
    int initialised = 0;
    int finalised = 0;
    MPI_Initialized(&initialised);
    MPI_Finalized(&finalised);
    if (finalised) throw ResourceError("MPI was already finalised in this process and cannot start again");
    if (!initialised) {
        // SERIALIZED: the GA may call the exchange from any one thread at a time, not only the one that started MPI.
        int provided = 0;
        MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SERIALIZED, &provided);
        if (provided < MPI_THREAD_SERIALIZED) {
            MPI_Finalize();
            throw ResourceError("this MPI library cannot be called from a thread other than the one that started it");
        }
        initialised_mpi_ = true;
    }
    // MPI_COMM_WORLD itself, not a duplicate: MPI_Comm_dup is a blocking collective that a stuck rank would hang.
    // MPI's own errors keep its handler, MPI_ERRORS_ARE_FATAL: they abort the job, never hang it.
    int rank = 0;
    int size = 1;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    rank_ = std::uint32_t(rank);
    ranks_ = std::uint32_t(size);
}

MpiExchange::~MpiExchange() {
    // After a failed step, or while an exception from this rank unwinds, finalising would wait for peers that
    // may never come (OpenMPI's finalize synchronises all ranks). Exiting without it makes mpirun end the job.
    if (failed_ || std::uncaught_exceptions() > 0) return;
    if (initialised_mpi_) MPI_Finalize();
}

void MpiExchange::fail(const std::string& message) {
    failed_ = true;
    throw ResourceError("rank " + std::to_string(rank_) + ": " + message);
}

std::vector<ga::MigrantPacket> MpiExchange::exchange(std::uint32_t generation, std::uint32_t islands_per_rank,
                                                     std::vector<ga::MigrantPacket> outgoing,
                                                     std::uint32_t expected) {
    if (failed_) fail("an earlier migrant exchange failed; this one cannot continue");
    if (islands_per_rank == 0) throw InputError("MPI exchange: islands_per_rank must be at least 1");

    // One message to every rank, itself included: [packets, then the packets].
    send_buffers_.assign(ranks_, std::vector<std::uint32_t>{0});
    for (const ga::MigrantPacket& packet : outgoing) {
        const std::uint32_t to = packet.to_island / islands_per_rank;
        if (to >= ranks_) {
            throw InputError("MPI exchange: island " + std::to_string(packet.to_island) + " would live on rank " +
                             std::to_string(to) + ", but the job has " + std::to_string(ranks_) + " ranks");
        }
        pack(packet, send_buffers_[to]);
        ++send_buffers_[to][0];
    }
    const int tag = int(generation % kTagLimit);
    send_requests_.assign(ranks_, MPI_REQUEST_NULL);
    for (std::uint32_t to = 0; to < ranks_; ++to) {
        const std::vector<std::uint32_t>& words = send_buffers_[to];
        MPI_Isend(words.data(), int(words.size()), MPI_UINT32_T, int(to), tag, MPI_COMM_WORLD, &send_requests_[to]);
    }

    // Poll until every rank's message is in and every send is taken, or the deadline passes.
    std::vector<ga::MigrantPacket> received;
    std::vector<bool> heard(ranks_, false);
    const auto start = std::chrono::steady_clock::now();
    for (;;) {
        bool progress = false;
        for (std::uint32_t from = 0; from < ranks_; ++from) {
            if (heard[from]) continue;
            int arrived = 0;
            MPI_Status status;
            MPI_Iprobe(int(from), tag, MPI_COMM_WORLD, &arrived, &status);
            if (!arrived) continue;
            int words = 0;
            MPI_Get_count(&status, MPI_UINT32_T, &words);
            std::vector<std::uint32_t> message(std::size_t(std::max(words, 0)));
            MPI_Recv(message.data(), words, MPI_UINT32_T, int(from), tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
            unpack(message, from, received);
            heard[from] = true;
            progress = true;
        }
        for (MPI_Request& request : send_requests_) {
            int done = 0;
            if (request != MPI_REQUEST_NULL) MPI_Test(&request, &done, MPI_STATUS_IGNORE);
        }
        const auto silent = std::find(heard.begin(), heard.end(), false);
        const auto untaken = std::find_if(send_requests_.begin(), send_requests_.end(),
                                          [](MPI_Request request) { return request != MPI_REQUEST_NULL; });
        if (silent == heard.end() && untaken == send_requests_.end()) break;
        if (std::chrono::steady_clock::now() - start >= timeout_) {
            const std::string after = " after " + seconds_text(timeout_) + " (generation " +
                                      std::to_string(generation) + "); a peer rank has died or is stuck";
            if (silent != heard.end()) fail("no migrants from rank " + std::to_string(silent - heard.begin()) + after);
            fail("rank " + std::to_string(untaken - send_requests_.begin()) + " took no migrants" + after);
        }
        // Migration steps are generations apart: a short sleep costs nothing and leaves the cores to the GA.
        if (!progress) std::this_thread::sleep_for(std::chrono::microseconds(100));
    }

    if (received.size() != expected) {
        throw std::runtime_error("rank " + std::to_string(rank_) + ": expected " + std::to_string(expected) +
                                 " migrant packets at generation " + std::to_string(generation) + ", received " +
                                 std::to_string(received.size()) + "; do all ranks run the same configuration?");
    }
    std::sort(received.begin(), received.end(), [](const ga::MigrantPacket& a, const ga::MigrantPacket& b) {
        return std::tie(a.problem, a.to_island, a.from_island) < std::tie(b.problem, b.to_island, b.from_island);
    });
    return received;
}

}  // namespace pe::mpi
