#include "run_size.hpp"

#include <iomanip>
#include <limits>
#include <sstream>
#include <string>

#include "../errors.hpp"

namespace pe::ga {

void check_candidates_fit(std::uint64_t populations, std::uint32_t chromosomes, std::uint32_t oversample) {
    const std::uint64_t slots = populations * chromosomes;
    check_host_memory(slots * oversample * 8 + slots * 8,
                      "ga: choosing the initial population from " + std::to_string(oversample) + " x " +
                          std::to_string(chromosomes) + " candidates for each of " + std::to_string(populations) +
                          " populations");
}

namespace {

// Before anything of the run's size is allocated (learned chaining's targets grow with the runs): every
// population's random stream named in 32 bits, and the genes, costs and targets within the backend's memory
// (create_batch then checks the whole batch).
void check_run_size(const Backend& backend, const Config& config, std::uint32_t clusters, std::uint32_t genes,
                    std::uint64_t target_floats) {
    const std::uint64_t problems = std::uint64_t(config.settings.size()) * config.trials * clusters;
    if (problems * config.islands.islands > std::numeric_limits<std::uint32_t>::max()) {
        throw InputError("ga: " + std::to_string(problems) + " problems x " + std::to_string(config.islands.islands) +
                         " islands are more populations than 32-bit random streams name (2^32 - 1)");
    }
    const std::uint64_t populations = problems * config.local_islands();
    // In long double: P x N x G can pass 2^64.
    const long double genes_and_costs = (long double)(populations) * config.population * (genes + 1.0L);
    const long double bytes = (genes_and_costs + target_floats + populations) * 4;
    const std::uint64_t memory = backend.limits().memory_bytes;
    if (memory && bytes > memory) {
        std::ostringstream message;
        message << "ga: a batch of " << populations << " populations x " << config.population << " x " << genes
                << " genes needs at least " << std::fixed << std::setprecision(0) << bytes << " bytes; the "
                << backend.name() << " backend has " << memory
                << " bytes of memory (a device's largest heap, or the host's available memory)";
        throw ResourceError(message.str());
    }
    if (config.resume_from.empty()) check_candidates_fit(populations, config.population, config.oversample);
}

}  // namespace

void check_walk_fits(const Backend& backend, const motion::Reference& reference, const Config& config) {
    const std::uint32_t t_count = reference.transforms();
    const std::uint64_t runs = std::uint64_t(config.settings.size()) * config.trials;
    if (config.layout == Layout::clustered) {
        const std::uint64_t row_sets = config.chaining == Chaining::learned ? runs : 1;
        check_run_size(backend, config, reference.frames, t_count, row_sets * reference.frames * 2 * t_count);
    } else {
        check_run_size(backend, config, 1, reference.frames * t_count, (reference.frames + 1) * std::uint64_t(t_count));
    }
}

void check_problem_fits(const Backend& backend, const Problem& problem, const Config& config) {
    check_run_size(backend, config, 1, problem.genes, problem.data.size());
}

}  // namespace pe::ga
