#include "checkpoint.hpp"

#include "../checkpoint_file.hpp"

namespace pe::ql {
namespace {

constexpr checkpoint::Format kFormat{"ql", "QL", {'P', 'E', 'Q', 'L', 'C', 'K', 'P', 'T'}, kCheckpointVersion};

std::string payload_of(const Checkpoint& state) {
    checkpoint::Writer out;
    out.put(state.fingerprint);
    out.put(state.iterations_done);
    out.put(state.characters);
    out.put(state.transforms);
    out.put(state.frames);
    out.put(state.max_actions);
    out.put_vector(state.learner_errors);
    out.put_vector(state.policies);
    out.put_vector(state.q_tables);
    return out.bytes();
}

Checkpoint checkpoint_of(const std::string& path, const std::string& payload) {
    checkpoint::Reader in(kFormat, path, payload.data(), payload.size());
    Checkpoint state;
    state.fingerprint = in.get<std::uint64_t>();
    state.iterations_done = in.get<std::uint32_t>();
    state.characters = in.get<std::uint32_t>();
    state.transforms = in.get<std::uint32_t>();
    state.frames = in.get<std::uint32_t>();
    state.max_actions = in.get<std::uint32_t>();
    state.learner_errors = in.get_vector<float>();
    state.policies = in.get_vector<std::uint32_t>();
    state.q_tables = in.get_vector<float>();
    const std::uint64_t learners = std::uint64_t(state.characters) * state.transforms;
    if (state.learner_errors.size() != learners * state.iterations_done ||
        state.policies.size() != learners * state.frames ||
        state.q_tables.size() != learners * state.frames * state.max_actions || !in.at_end()) {
        in.malformed();
    }
    return state;
}

}  // namespace

std::uint64_t fingerprint(const Config& config, const motion::Reference& reference) {
    checkpoint::Writer out;
    out.put(config.characters);
    out.put(config.iterations);
    out.put(config.steps);
    out.put(config.alpha);
    out.put(config.gamma);
    out.put(config.lambda);
    out.put(config.epsilon_first);
    out.put(config.epsilon_last);
    out.put(config.trace_cut);
    out.put(config.translation_actions);
    out.put(config.rotation_actions);
    out.put(std::uint64_t(config.action_values.size()));
    for (const std::vector<float>& set : config.action_values) out.put_vector(set);
    out.put(config.seed);
    checkpoint::put_reference(out, reference);
    return checkpoint::fnv1a64(out.bytes().data(), out.bytes().size());
}

void write_checkpoint(const std::string& path, const Checkpoint& state) {
    checkpoint::write_file(path, kFormat, payload_of(state));
}

Checkpoint read_checkpoint(const std::string& path) {
    return checkpoint_of(path, checkpoint::read_payload(path, kFormat));
}

}  // namespace pe::ql
