// QL checkpoints: everything ql::run needs to continue after an iteration as if it had never stopped. Every random
// draw is keyed by (seed, episode, character, transform) and the Q tables are the learners' whole state, so a
// resumed run repeats the uninterrupted one bit for bit on the same backend.
//
// File format: host/checkpoint_file.hpp, the magic "PEQLCKPT".
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "../motion/reference.hpp"
#include "ql.hpp"

namespace pe::ql {

inline constexpr std::uint32_t kCheckpointVersion = 1;

struct Checkpoint {
    std::uint64_t fingerprint = 0;        // of the config and reference that produced it (see fingerprint())
    std::uint32_t iterations_done = 0;
    std::uint32_t characters = 0, transforms = 0, frames = 0, max_actions = 0;
    std::vector<float> learner_errors;           // [iteration < iterations_done][transform][character]
    std::vector<std::uint32_t> policies;         // [character][transform][frame]: greedy after iterations_done
    std::vector<float> q_tables;                 // [character][transform][frame][max_actions]
};

// A hash of everything that decides a run's course: every Config field but keep_q_tables and the checkpoint
// paths (the iterations included: they set the exploration schedule), and the reference motion.
std::uint64_t fingerprint(const Config& config, const motion::Reference& reference);

// Atomic (temporary file, fsync, rename). Throws InputError where the file cannot be written.
void write_checkpoint(const std::string& path, const Checkpoint& checkpoint);

// Throws InputError naming the file and the problem: unreadable, not a QL checkpoint, another version,
// truncated, corrupt (checksum) or inconsistent.
Checkpoint read_checkpoint(const std::string& path);

}  // namespace pe::ql
