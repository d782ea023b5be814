// The paper's Q-learning controller (section 5) for a batch of B characters at once: one learner ("QL node") per
// learnable transformation of each character, all learning in one dispatch on the Vulkan backend, or threaded over
// learners on the CPU backend, from the same kernel source (kernels/ql.h) and the same random numbers.
//
// Semantics (the paper leaves these open; docs/design.md "Q-learning" says why):
// - State: the frame f (0..F-1), transitions f -> f+1, the episode ends after frame F-1.
// - Actions: A increments of the learner's transformation; by default evenly spaced with 0 included,
//   value_k = (k - A/2) * m / max((A-1)/2, 1), m the largest |increment| of that transformation in the reference:
//   exactly [-m, m] for odd A (the 11 translation actions), one step past -m for even A (the 40 rotation ones).
// - Learned value: learned(f) = learned(f-1) + value of frame f's action, learned(-1) = the reference's start.
// - Reward of frame f's action: -|learned(f) - original(f)|.
// - Step: one episode, frame 0 to F-1 (F Q-updates, each walking the trace list); iteration: `steps` episodes at
//   one epsilon, then the greedy policy's motion is rolled out and its error recorded.
// - Error (the paper's Figure 8): mean |learned - original| over all frames and transformations of a character.
// - Exploration: epsilon-greedy, epsilon linear from epsilon_first (iteration 0) to epsilon_last (the last one).
#pragma once
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "../backend.hpp"
#include "../motion/reference.hpp"

namespace pe::ql {

struct Config {
    std::uint32_t characters = 1;          // B: independent characters, each with one learner per transformation
    std::uint32_t iterations = 20;         // the paper: 20
    std::uint32_t steps = 40;              // episodes per iteration; the paper: 20 (rough) or 40 (accurate)
    float alpha = 0.1f;                    // learning rate, (0, 1]; the paper: 0.1
    float gamma = 0.9f;                    // discount, [0, 1); the paper: 0.9
    float lambda = 0.9f;                   // trace decay, [0, 1]
    float epsilon_first = 0.1f;            // exploration rate of the first iteration, [0, 1]
    float epsilon_last = 0.0f;             // and of the last
    // [0, 1]: an update walks the traces back only while (gamma*lambda)^k >= trace_cut, bounding an episode's work
    // to F x log(trace_cut)/log(gamma*lambda) trace steps instead of F^2/2; 0 (the default) walks every trace.
    float trace_cut = 0.0f;
    std::uint32_t translation_actions = 11;   // channels whose names end in "position"
    std::uint32_t rotation_actions = 40;      // every other channel
    // Per transformation, explicit action values replacing the evenly spaced default; empty: the default.
    std::vector<std::vector<float>> action_values;
    std::uint64_t seed = 1;
    bool keep_q_tables = false;            // copy every learner's final Q table into the Result
    // The run's state is written to checkpoint_path (empty: never) after every checkpoint_every-th iteration and
    // after the last; resume_from (empty: a new run) continues the run its checkpoint holds, with the same config.
    std::string checkpoint_path;
    std::uint32_t checkpoint_every = 10;
    std::string resume_from;

    // Throws InputError for a parameter outside its range (fewer than 2 actions, B = 0, ...).
    void validate() const;
};

struct Result {
    std::uint32_t characters = 0, transforms = 0, frames = 0, iterations = 0;
    // Per iteration: the mean, smallest and largest error over characters.
    std::vector<double> error_mean, error_min, error_max;
    std::vector<float> character_errors;               // [iteration][character]
    std::vector<std::vector<float>> action_values;     // per transformation, the values learned with
    std::vector<std::uint32_t> greedy_actions;         // [character][transform][frame], after the last iteration
    std::uint32_t best_character = 0;                  // the lowest error after the last iteration, first on ties
    std::uint32_t max_actions = 0;
    std::vector<float> q_tables;   // Config::keep_q_tables: [character][transform][frame][max_actions], zero-padded
    std::uint64_t q_updates = 0;   // B x T x iterations x steps x F, of the iterations this run learned (not resumed)
    double learn_seconds = 0;      // the learning itself: the dispatches with their submits, or the threaded loops
    std::optional<double> device_seconds;   // Vulkan: the device's own time, where it has timestamps
    // What crossed between host and backend in the run's session: the problem (and resumed tables) up; the
    // errors and policies once at the end, the tables only for checkpoints and keep_q_tables; nothing per
    // iteration (progress reports only count them).
    QlTraffic traffic;

    // The greedy policy's motion of one character, shaped like the reference.
    motion::Reference motion(const motion::Reference& reference, std::uint32_t character) const;
    float final_error(std::uint32_t character) const { return character_errors[std::size_t(iterations - 1) * characters + character]; }
};

// The action values each transformation learns with: Config::action_values, or the evenly spaced default.
std::vector<std::vector<float>> action_values_for(const motion::Reference& reference, const Config& config);

// Called after each iteration with the number of iterations done (of Config::iterations).
using Progress = std::function<void(std::uint32_t iterations_done)>;

// Learns the reference with B characters. Throws InputError for a bad config, reference or checkpoint,
// ResourceError when the batch does not fit the backend's memory, all before any work. The run is one backend
// session (QlSession): with a progress callback (or checkpoints) it advances an iteration (or up to the next
// checkpoint) at a time, its Q tables kept in the backend between advances and read back only for a checkpoint
// and, with keep_q_tables, at the end: the same results as one advance.
Result run(Backend& backend, const motion::Reference& reference, const Config& config, const Progress& progress = {});

// A walking-like stand-in reference: F frames of waist z and y translation (cm) and the x-rotations of both hips
// and knees (degrees), until the CLI reads motion capture.
motion::Reference synthetic_walk(std::uint32_t frames = 25);

}  // namespace pe::ql
