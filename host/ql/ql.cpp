#include "ql.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "../errors.hpp"
#include "checkpoint.hpp"

namespace pe::ql {
namespace {

bool is_translation(const std::string& channel) {
    const std::string suffix = "position";
    return channel.size() >= suffix.size() && channel.compare(channel.size() - suffix.size(), suffix.size(), suffix) == 0;
}

void check_actions(const char* what, std::uint32_t count) {
    if (count < 2) throw InputError(std::string("ql: ") + what + " must be at least 2, got " + std::to_string(count));
}

void check_reference(const motion::Reference& reference, const Config& config) {
    const std::uint32_t transforms = reference.transforms();
    if (transforms == 0 || reference.frames == 0) throw InputError("ql: the reference has no frames or no channels");
    if (reference.start.size() != transforms || reference.values.size() != std::size_t(reference.frames) * transforms) {
        throw InputError("ql: the reference's start or values do not match its " + std::to_string(transforms) +
                         " channels x " + std::to_string(reference.frames) + " frames");
    }
    const auto finite = [](float v) { return std::isfinite(v); };
    if (!std::all_of(reference.start.begin(), reference.start.end(), finite) ||
        !std::all_of(reference.values.begin(), reference.values.end(), finite)) {
        throw InputError("ql: the reference holds a value that is not a finite number");
    }
    if (!config.action_values.empty() && config.action_values.size() != transforms) {
        throw InputError("ql: " + std::to_string(config.action_values.size()) + " action value sets given for " +
                         std::to_string(transforms) + " channels");
    }
    // Episode e, frame f draws Philox block e * ceil(F/2) + f/2: every block of a run must have its own counter.
    const std::uint64_t blocks = std::uint64_t(config.iterations) * config.steps * ((reference.frames + 1) / 2);
    if (blocks > std::numeric_limits<std::uint32_t>::max()) {
        throw InputError("ql: iterations x steps x frames is too large for the random streams (" +
                         std::to_string(blocks) + " Philox blocks per learner, at most 2^32)");
    }
}

QlProblem problem_of(const motion::Reference& reference, const std::vector<std::vector<float>>& values) {
    QlProblem problem;
    problem.frames = reference.frames;
    problem.transforms = reference.transforms();
    for (const auto& set : values) problem.max_actions = std::max(problem.max_actions, std::uint32_t(set.size()));
    problem.start = reference.start;
    problem.original = reference.values;
    problem.action_values.assign(std::size_t(problem.transforms) * problem.max_actions, 0.0f);
    for (std::uint32_t t = 0; t < problem.transforms; ++t) {
        std::copy(values[t].begin(), values[t].end(), problem.action_values.begin() + std::size_t(t) * problem.max_actions);
        problem.action_counts.push_back(std::uint32_t(values[t].size()));
    }
    return problem;
}

// The results live in host memory on both backends; a batch whose results cannot fit is refused up front.
// `tables`: the Q tables are held on the host (resumed from, kept, or checkpointed). Returns the bytes, which a
// session keeping its learners in host memory counts beside its own (QlSchedule::host_bytes_held).
std::uint64_t check_host_memory(const Config& config, const QlProblem& problem, bool tables) {
    const std::uint64_t per_character =
        std::uint64_t(problem.transforms) *
            (config.iterations + problem.frames + (tables ? problem.frames * problem.max_actions : 0)) +
        config.iterations;
    const std::uint64_t needed = std::uint64_t(config.characters) * per_character * 4;
    check_ql_host_memory(needed, "the results of " + std::to_string(config.characters) + " characters");
    return needed;
}

// The character errors of every iteration and their mean, smallest and largest, from the learners' sums over
// frames [iteration][transform][character]. Summed in transform order: the same float sums on both backends.
void record_errors(const std::vector<float>& learner_errors, std::uint32_t frames, Result& result) {
    const std::uint32_t characters = result.characters, transforms = result.transforms;
    const float values_per_character = float(frames) * float(transforms);
    result.character_errors.resize(std::size_t(result.iterations) * characters);
    for (std::uint32_t i = 0; i < result.iterations; ++i) {
        double sum = 0, smallest = std::numeric_limits<double>::infinity(), largest = 0;
        for (std::uint32_t c = 0; c < characters; ++c) {
            float error_sum = 0.0f;
            for (std::uint32_t t = 0; t < transforms; ++t) {
                error_sum += learner_errors[(std::size_t(i) * transforms + t) * characters + c];
            }
            const float error = error_sum / values_per_character;
            result.character_errors[std::size_t(i) * characters + c] = error;
            sum += error;
            smallest = std::min(smallest, double(error));
            largest = std::max(largest, double(error));
        }
        result.error_mean.push_back(sum / characters);
        result.error_min.push_back(smallest);
        result.error_max.push_back(largest);
    }
}

QlSchedule schedule_of(const Config& config) {
    return {.characters = config.characters,
            .iterations = config.iterations,
            .steps = config.steps,
            .alpha = config.alpha,
            .gamma = config.gamma,
            .lambda = config.lambda,
            .epsilon_first = config.epsilon_first,
            .epsilon_last = config.epsilon_last,
            .trace_cut = config.trace_cut,
            .seed = config.seed,
            .keep_q_tables = config.keep_q_tables,
            .first_iteration = 0,
            .end_iteration = config.iterations};
}

// Where the run starts: from Q = 0, or from the checkpoint it resumes, checked against this config and reference.
Checkpoint starting_state(const Config& config, const motion::Reference& reference, const QlProblem& problem) {
    Checkpoint state{.fingerprint = fingerprint(config, reference),
                     .characters = config.characters,
                     .transforms = problem.transforms,
                     .frames = problem.frames,
                     .max_actions = problem.max_actions};
    if (config.resume_from.empty()) return state;
    Checkpoint resumed = read_checkpoint(config.resume_from);
    if (resumed.fingerprint != state.fingerprint) {
        throw InputError("ql: the checkpoint " + config.resume_from +
                         " comes from another configuration or reference motion: resume with the flags of the run "
                         "that wrote it");
    }
    if (resumed.characters != state.characters || resumed.transforms != state.transforms ||
        resumed.frames != state.frames || resumed.max_actions != state.max_actions ||
        resumed.iterations_done > config.iterations) {
        throw InputError("ql: the checkpoint " + config.resume_from + " is inconsistent with its own configuration");
    }
    return resumed;
}

// The end of the session's next advance: the next checkpoint, the next iteration when progress is reported, or
// the end of the run.
std::uint32_t call_end(std::uint32_t done, const Config& config, bool reports_progress) {
    std::uint64_t end = config.iterations;
    if (!config.checkpoint_path.empty()) {
        end = std::min<std::uint64_t>(end, (std::uint64_t(done) / config.checkpoint_every + 1) * config.checkpoint_every);
    }
    if (reports_progress) end = std::min<std::uint64_t>(end, done + 1);
    return std::uint32_t(end);
}

// Brings `state` up to the session's iterations: the errors of the iterations since it was last brought up (or
// since the checkpoint it resumes), the policies, and the Q tables where asked.
void read_state(QlSession& session, bool tables, Checkpoint& state) {
    const std::vector<float> errors = session.learner_errors(state.iterations_done);
    state.learner_errors.insert(state.learner_errors.end(), errors.begin(), errors.end());
    state.policies = session.policies();
    if (tables) state.q_tables = session.q_tables();
    state.iterations_done = session.iterations_done();
}

// Learns from `state` to the end of the run in one backend session, call by call, checkpointing and reporting as
// it goes. The tables stay in the backend: they are read for a checkpoint and, where kept, at the end.
// `held`: the host memory the run's results take.
void learn(Backend& backend, const QlProblem& problem, const Config& config, std::uint64_t held,
           const Progress& progress, Checkpoint& state, Result& result) {
    if (state.iterations_done == config.iterations) return;   // resumed from the last checkpoint: nothing to learn
    QlSchedule schedule = schedule_of(config);
    schedule.first_iteration = state.iterations_done;
    schedule.start_q_tables = state.q_tables;   // empty at the start of a new run: Q = 0
    schedule.host_bytes_held = held;
    const std::unique_ptr<QlSession> session = backend.start_ql(problem, schedule);
    while (session->iterations_done() < config.iterations) {
        const std::uint32_t first = session->iterations_done();
        session->advance(call_end(first, config, bool(progress)));
        const std::uint32_t done = session->iterations_done();
        result.q_updates += std::uint64_t(config.characters) * problem.transforms * (done - first) * config.steps *
                            problem.frames;
        const bool due = done % config.checkpoint_every == 0 || done == config.iterations;
        if (!config.checkpoint_path.empty() && due) {
            read_state(*session, true, state);
            write_checkpoint(config.checkpoint_path, state);
        }
        if (progress) progress(done);
    }
    // The last iteration's checkpoint has read everything already.
    if (state.iterations_done != config.iterations) read_state(*session, config.keep_q_tables, state);
    result.learn_seconds = session->learn_seconds();
    result.device_seconds = session->device_seconds();
    result.traffic = session->traffic();
}

}  // namespace

void Config::validate() const {
    if (characters == 0) throw InputError("ql: characters (B) must be at least 1");
    if (iterations == 0) throw InputError("ql: iterations must be at least 1");
    if (steps == 0) throw InputError("ql: steps must be at least 1");
    if (!(alpha > 0.0f && alpha <= 1.0f)) throw InputError("ql: alpha must be in (0, 1], got " + std::to_string(alpha));
    if (!(gamma >= 0.0f && gamma < 1.0f)) throw InputError("ql: gamma must be in [0, 1), got " + std::to_string(gamma));
    if (!(lambda >= 0.0f && lambda <= 1.0f)) throw InputError("ql: lambda must be in [0, 1], got " + std::to_string(lambda));
    if (!(epsilon_first >= 0.0f && epsilon_first <= 1.0f) || !(epsilon_last >= 0.0f && epsilon_last <= 1.0f)) {
        throw InputError("ql: epsilon_first and epsilon_last must be in [0, 1]");
    }
    if (!(trace_cut >= 0.0f && trace_cut <= 1.0f)) {
        throw InputError("ql: trace_cut must be in [0, 1], got " + std::to_string(trace_cut));
    }
    if (checkpoint_every == 0) throw InputError("ql: checkpoint_every must be at least 1");
    check_actions("translation actions", translation_actions);
    check_actions("rotation actions", rotation_actions);
    for (const auto& set : action_values) {
        check_actions("an action value set's size", std::uint32_t(set.size()));
        if (!std::all_of(set.begin(), set.end(), [](float v) { return std::isfinite(v); })) {
            throw InputError("ql: an action value is not a finite number");
        }
    }
}

std::vector<std::vector<float>> action_values_for(const motion::Reference& reference, const Config& config) {
    if (!config.action_values.empty()) return config.action_values;
    std::vector<std::vector<float>> values(reference.transforms());
    for (std::uint32_t t = 0; t < reference.transforms(); ++t) {
        const float largest = reference.largest_increment(t);
        const std::uint32_t count = is_translation(reference.channels[t]) ? config.translation_actions : config.rotation_actions;
        const float spacing = largest / float(std::max<std::uint32_t>((count - 1) / 2, 1));
        for (std::uint32_t k = 0; k < count; ++k) values[t].push_back(float(int(k) - int(count / 2)) * spacing);
    }
    return values;
}

motion::Reference Result::motion(const motion::Reference& reference, std::uint32_t character) const {
    motion::Reference learned{reference.channels, reference.start, frames, {}};
    learned.values.resize(std::size_t(frames) * transforms);
    for (std::uint32_t t = 0; t < transforms; ++t) {
        float value = reference.start[t];
        for (std::uint32_t f = 0; f < frames; ++f) {
            value += action_values[t][greedy_actions[(std::size_t(character) * transforms + t) * frames + f]];
            learned.values[std::size_t(f) * transforms + t] = value;
        }
    }
    return learned;
}

Result run(Backend& backend, const motion::Reference& reference, const Config& config, const Progress& progress) {
    config.validate();
    check_reference(reference, config);
    Result result;
    result.action_values = action_values_for(reference, config);
    const QlProblem problem = problem_of(reference, result.action_values);
    const std::uint64_t held = check_host_memory(
        config, problem, config.keep_q_tables || !config.checkpoint_path.empty() || !config.resume_from.empty());
    Checkpoint state = starting_state(config, reference, problem);
    learn(backend, problem, config, held, progress, state, result);

    const std::uint32_t characters = config.characters;
    result.characters = characters;
    result.transforms = problem.transforms;
    result.frames = problem.frames;
    result.iterations = config.iterations;
    result.max_actions = problem.max_actions;
    result.greedy_actions = std::move(state.policies);
    if (config.keep_q_tables) result.q_tables = std::move(state.q_tables);

    record_errors(state.learner_errors, problem.frames, result);
    for (std::uint32_t c = 1; c < characters; ++c) {
        if (result.final_error(c) < result.final_error(result.best_character)) result.best_character = c;
    }
    return result;
}

motion::Reference synthetic_walk(std::uint32_t frames) {
    motion::Reference walk;
    walk.channels = {"Hips.Zposition",       "Hips.Yposition",       "LeftUpLeg.Xrotation",
                     "RightUpLeg.Xrotation", "LeftLeg.Xrotation",    "RightLeg.Xrotation"};
    walk.frames = frames;
    // Frame -1 is the start pose; the cycle's phase advances one F-th of a turn per frame.
    const auto pose = [frames](int f) {
        const double phase = 2.0 * std::numbers::pi * f / frames;
        return std::vector<float>{
            float(1.5 * f + 0.3 * std::sin(2.0 * phase)),                  // forward, with a little surge
            float(90.0 + 1.0 * std::cos(2.0 * phase)),                     // the waist bobs twice a cycle
            float(25.0 * std::sin(phase)),                                 // hips swing in opposition
            float(25.0 * std::sin(phase + std::numbers::pi)),
            float(30.0 * (1.0 - std::cos(phase + 0.5))),                   // knees flex 0..60 degrees
            float(30.0 * (1.0 - std::cos(phase + 0.5 + std::numbers::pi))),
        };
    };
    walk.start = pose(-1);
    for (std::uint32_t f = 0; f < frames; ++f) {
        const std::vector<float> values = pose(int(f));
        walk.values.insert(walk.values.end(), values.begin(), values.end());
    }
    return walk;
}

}  // namespace pe::ql
