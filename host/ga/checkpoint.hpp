// GA checkpoints: everything ga::run needs to continue after a generation as if it had never stopped. Every
// random draw is keyed by (seed, population, generation), so a resumed run repeats the uninterrupted one bit for
// bit on the same backend.
//
// File format (host/checkpoint_file.hpp, little-endian): the magic "PEGACKPT", a u32 version, a u32 of zero, the
// u64 payload length and the FNV-1a 64 hash of the payload, then the payload. Files are written to a temporary
// name, fsynced and renamed.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "../batch.hpp"
#include "ga.hpp"
#include "problem.hpp"
#include "../motion/reference.hpp"

namespace pe::ga {

// 2: per-transformation gene ranges, distinct crossover cuts and the chaining changed how a run goes on, so a
// version 1 checkpoint would resume into another run than the one that wrote it.
// 3: learned chaining moves the bases once a generation, so they no longer follow from the best chromosomes and
// are stored.
// 4: the migrant counters are stored, so a resumed run reports the whole run's migrants.
inline constexpr std::uint32_t kCheckpointVersion = 4;

// A population's host-side state: its costs and whether it still evolves.
struct PopulationState {
    std::vector<float> costs;
    std::vector<std::uint32_t> order;   // chromosomes, best first
    // Not stored: it follows from the result and the config (still_running), so a finished run can be resumed
    // with a larger MI.
    bool running = true;
    PopulationResult result;
};

// Whether a population with this result breeds another generation under `config`.
bool still_running(const PopulationResult& result, const Config& config);

struct Checkpoint {
    std::uint64_t fingerprint = 0;      // of the config and reference that produced it (see fingerprint())
    std::uint32_t generation = 0;       // the last generation bred
    BatchShape shape;
    std::vector<PopulationState> populations;
    std::vector<std::vector<float>> motion_error_curves;   // per trial, Config::follow_motion_error
    std::uint64_t evaluations = 0;
    std::uint64_t bytes_to_backend = 0;
    std::uint64_t bytes_from_backend = 0;
    std::uint64_t migrants_moved = 0;
    std::uint64_t migrants_sent = 0;
    std::uint64_t migrants_received = 0;
    std::vector<float> genes;           // [population][chromosome][gene], as Backend::read_genes gives them
    // Learned chaining: every cluster's base, [run x clusters + cluster][transform]; empty otherwise.
    std::vector<float> bases;
};

// A hash of everything that decides a run's course: every Config field but max_generations and the checkpoint
// paths, and the reference motion.
std::uint64_t fingerprint(const Config& config, const motion::Reference& reference);
// The same for another problem: its kernel's name, G, m and data.
std::uint64_t fingerprint(const Config& config, const Problem& problem);

// Atomic: a temporary file in the same folder, fsynced, renamed over `path`. Throws InputError where the file
// cannot be written.
void write_checkpoint(const std::string& path, const Checkpoint& checkpoint);

// Throws InputError naming the file and the problem: unreadable, not a checkpoint, another version, truncated,
// corrupt (checksum) or inconsistent.
Checkpoint read_checkpoint(const std::string& path);

// Refuses (InputError) a checkpoint this run cannot continue, before anything is allocated: another
// configuration or reference (`expected_fingerprint`), another batch shape or number of runs, another number of
// cluster bases, or a generation beyond the maximum.
void check_resumable(const Checkpoint& checkpoint, const Config& config, std::uint64_t expected_fingerprint,
                     const BatchShape& shape, std::uint32_t runs, std::size_t base_values);

}  // namespace pe::ga
