// Migrants between the ranks of an MPI job (OpenMPI): the MigrantExchange the GA calls at each migration step
// when islands live in several processes. Built only when CMake finds MPI (POPENGINE_HAVE_MPI).
#pragma once
#include <chrono>
#include <cstdint>
#include <vector>

#include <mpi.h>

#include "../ga/islands.hpp"

namespace pe::mpi {

// Protocol: at every exchange each rank sends exactly one message to every rank, itself included, with the
// packets addressed to that rank (possibly none), tagged by the generation. A receiver therefore knows whom it
// still waits for, and a timeout can name the silent rank; every step is also a liveness check of all ranks.
// The cost, ranks - 1 small messages per rank and step, is nothing next to a generation.
//
// Nothing blocks: sends are MPI_Isend, receives are polled with MPI_Iprobe, and a step that is not complete
// after `timeout` throws ResourceError. The exchange is then unusable, and its destructor (as during any
// exception's unwinding) skips MPI_Finalize, which in OpenMPI synchronises with every rank, the dead one too: the
// process exits without it, and mpirun ends the whole job with a non-zero status.
class MpiExchange final : public ga::MigrantExchange {
public:
    static constexpr std::chrono::seconds default_timeout{60};

    // Initialises MPI unless it already is. POPENGINE_MPI_TIMEOUT_S (seconds, > 0) overrides `timeout`.
    explicit MpiExchange(std::chrono::duration<double> timeout = default_timeout);
    ~MpiExchange() override;
    MpiExchange(const MpiExchange&) = delete;
    MpiExchange& operator=(const MpiExchange&) = delete;

    std::uint32_t rank() const override { return rank_; }
    std::uint32_t ranks() const override { return ranks_; }
    std::chrono::duration<double> timeout() const { return timeout_; }

    std::vector<ga::MigrantPacket> exchange(std::uint32_t generation, std::uint32_t islands_per_rank,
                                            std::vector<ga::MigrantPacket> outgoing,
                                            std::uint32_t expected) override;

private:
    [[noreturn]] void fail(const std::string& message);

    bool initialised_mpi_ = false;    // this object called MPI_Init_thread, so it calls MPI_Finalize
    bool failed_ = false;
    std::uint32_t rank_ = 0;
    std::uint32_t ranks_ = 1;
    std::chrono::duration<double> timeout_;
    // The last step's send buffers and requests: MPI owns them until the sends complete, so after a failed
    // step (a send never taken) they must outlive the exchange call.
    std::vector<std::vector<std::uint32_t>> send_buffers_;
    std::vector<MPI_Request> send_requests_;
};

}  // namespace pe::mpi
