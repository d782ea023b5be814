#include "checkpoint.hpp"

#include "../checkpoint_file.hpp"
#include "../errors.hpp"

namespace pe::ga {
namespace {

using checkpoint::Reader;
using checkpoint::Writer;

constexpr checkpoint::Format kFormat{"ga", "GA", {'P', 'E', 'G', 'A', 'C', 'K', 'P', 'T'}, kCheckpointVersion};

std::string payload_of(const Checkpoint& checkpoint) {
    Writer out;
    out.put(checkpoint.fingerprint);
    out.put(checkpoint.generation);
    out.put(checkpoint.shape.populations);
    out.put(checkpoint.shape.chromosomes);
    out.put(checkpoint.shape.genes);
    out.put(checkpoint.evaluations);
    out.put(checkpoint.bytes_to_backend);
    out.put(checkpoint.bytes_from_backend);
    out.put(checkpoint.migrants_moved);
    out.put(checkpoint.migrants_sent);
    out.put(checkpoint.migrants_received);
    for (const PopulationState& state : checkpoint.populations) {
        out.put(state.result.generations);
        out.put(state.result.best_cost);
        out.put_vector(state.result.best_cost_curve);
        out.put_vector(state.costs);
        out.put_vector(state.order);
    }
    out.put(std::uint64_t(checkpoint.motion_error_curves.size()));
    for (const std::vector<float>& curve : checkpoint.motion_error_curves) out.put_vector(curve);
    out.put_vector(checkpoint.genes);
    out.put_vector(checkpoint.bases);
    return out.bytes();
}

// A population's rank order names each of its slots once: the engine breeds over the slots it names last.
void check_permutation(const std::string& path, std::uint32_t population, const std::vector<std::uint32_t>& order) {
    std::vector<bool> named(order.size(), false);
    for (std::uint32_t slot : order) {
        if (slot >= order.size() || named[slot]) {
            throw InputError("ga: the checkpoint " + path + " is inconsistent: population " +
                             std::to_string(population) + "'s order is not a permutation of its " +
                             std::to_string(order.size()) + " slots (slot " +
                             std::to_string(slot) + (slot >= order.size() ? " is outside them)" : " appears twice)"));
        }
        named[slot] = true;
    }
}

Checkpoint checkpoint_of(const std::string& path, const char* payload, std::size_t bytes) {
    Reader in(kFormat, path, payload, bytes);
    Checkpoint checkpoint;
    checkpoint.fingerprint = in.get<std::uint64_t>();
    checkpoint.generation = in.get<std::uint32_t>();
    checkpoint.shape.populations = in.get<std::uint32_t>();
    checkpoint.shape.chromosomes = in.get<std::uint32_t>();
    checkpoint.shape.genes = in.get<std::uint32_t>();
    checkpoint.evaluations = in.get<std::uint64_t>();
    checkpoint.bytes_to_backend = in.get<std::uint64_t>();
    checkpoint.bytes_from_backend = in.get<std::uint64_t>();
    checkpoint.migrants_moved = in.get<std::uint64_t>();
    checkpoint.migrants_sent = in.get<std::uint64_t>();
    checkpoint.migrants_received = in.get<std::uint64_t>();
    // Each population takes at least its fixed fields: a count beyond the bytes left is refused before allocating.
    if (checkpoint.shape.populations > bytes / 32) in.malformed();
    checkpoint.populations.resize(checkpoint.shape.populations);
    for (PopulationState& state : checkpoint.populations) {
        state.result.generations = in.get<std::uint32_t>();
        state.result.best_cost = in.get<float>();
        state.result.best_cost_curve = in.get_vector<float>();
        state.costs = in.get_vector<float>();
        state.order = in.get_vector<std::uint32_t>();
        if (state.costs.size() != checkpoint.shape.chromosomes || state.order.size() != checkpoint.shape.chromosomes ||
            state.result.best_cost_curve.empty()) {
            in.malformed();
        }
        check_permutation(path, std::uint32_t(&state - checkpoint.populations.data()), state.order);
    }
    const auto trials = in.get<std::uint64_t>();
    if (trials > bytes / 8) in.malformed();
    checkpoint.motion_error_curves.resize(trials);
    for (std::vector<float>& curve : checkpoint.motion_error_curves) curve = in.get_vector<float>();
    checkpoint.genes = in.get_vector<float>();
    checkpoint.bases = in.get_vector<float>();
    if (checkpoint.genes.size() != checkpoint.shape.chromosome_count() * checkpoint.shape.genes || !in.at_end()) {
        in.malformed();
    }
    return checkpoint;
}

}  // namespace

bool still_running(const PopulationResult& result, const Config& config) {
    // AC 0 means never, also for a problem whose costs go below 0.
    const bool reached = config.acceptable_cost > 0.0 && result.best_cost < config.acceptable_cost;
    return !reached && result.generations < config.max_generations;
}

namespace {

void put_config(Writer& out, const Config& config) {
    out.put(config.population);
    out.put(config.keep_fraction);
    out.put(config.oversample);
    out.put(std::uint64_t(config.settings.size()));
    for (const Setting& setting : config.settings) {
        out.put(setting.pairing);
        out.put(setting.mating);
    }
    out.put(config.trials);
    out.put(config.blend_rate);
    out.put(config.mutation_rate);
    out.put(config.tournament_size);
    out.put(config.acceptable_cost);
    out.put(config.layout);
    out.put(config.chaining);
    out.put(config.cost);
    out.put(config.seed);
    out.put(config.follow_motion_error);
    out.put(config.islands.islands);
    out.put(config.islands.topology);
    out.put(config.islands.replacement);
    out.put(config.islands.period);
    out.put(config.islands.migrants);
    // A rank's checkpoint holds its own islands: it resumes on the same rank of the same job shape.
    out.put(config.exchange ? config.exchange->rank() : 0u);
    out.put(config.exchange ? config.exchange->ranks() : 1u);
}

}  // namespace

std::uint64_t fingerprint(const Config& config, const motion::Reference& reference) {
    Writer out;
    put_config(out, config);
    checkpoint::put_reference(out, reference);
    return checkpoint::fnv1a64(out.bytes().data(), out.bytes().size());
}

std::uint64_t fingerprint(const Config& config, const Problem& problem) {
    Writer out;
    put_config(out, config);
    out.put_string(problem.kernels->name);
    // The kernel itself, so that an edited problem under the same name does not resume an old run.
    out.put_vector(std::vector<std::uint32_t>(problem.kernels->breed.begin(), problem.kernels->breed.end()));
    out.put(problem.genes);
    out.put(problem.gene_range);
    out.put_vector(problem.data);
    // The kernels of a host cost only breed: its name stands for the cost.
    if (problem.host_cost) out.put_string("host cost " + problem.name);
    return checkpoint::fnv1a64(out.bytes().data(), out.bytes().size());
}

void check_resumable(const Checkpoint& checkpoint, const Config& config, std::uint64_t expected_fingerprint,
                     const BatchShape& shape, std::uint32_t runs, std::size_t base_values) {
    if (checkpoint.fingerprint != expected_fingerprint) {
        throw InputError("ga: the checkpoint " + config.resume_from +
                         " comes from another configuration or reference motion: only --mi may differ from the run "
                         "that wrote it");
    }
    if (checkpoint.shape.populations != shape.populations || checkpoint.shape.chromosomes != shape.chromosomes ||
        checkpoint.shape.genes != shape.genes || checkpoint.motion_error_curves.size() != runs) {
        throw InputError("ga: the checkpoint " + config.resume_from + " holds a batch of " +
                         checkpoint.shape.to_string() + ", this run needs " + shape.to_string());
    }
    if (checkpoint.bases.size() != base_values) {
        throw InputError("ga: the checkpoint " + config.resume_from + " holds " + std::to_string(checkpoint.bases.size()) +
                         " cluster base values, this run needs " + std::to_string(base_values));
    }
    if (checkpoint.generation > config.max_generations) {
        throw InputError("ga: the checkpoint " + config.resume_from + " is at generation " +
                         std::to_string(checkpoint.generation) + ", beyond the maximum generations MI " +
                         std::to_string(config.max_generations));
    }
}

void write_checkpoint(const std::string& path, const Checkpoint& checkpoint) {
    checkpoint::write_file(path, kFormat, payload_of(checkpoint));
}

Checkpoint read_checkpoint(const std::string& path) {
    const std::string payload = checkpoint::read_payload(path, kFormat);
    return checkpoint_of(path, payload.data(), payload.size());
}

}  // namespace pe::ga
