#include "backend.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>

#include "errors.hpp"
#include "kernel_math.hpp"

namespace pe {

Batch::Batch(const BatchShape& shape, Targets targets, std::uint32_t tile_width)
    : shape_(shape), layout_(TileLayout::of(shape, tile_width)), targets_(std::move(targets)) {
    targets_.validate();
    if (targets_.genes != shape.genes) {
        throw InputError("batch: targets describe " + std::to_string(targets_.genes) + " genes, the batch has " +
                         std::to_string(shape.genes));
    }
    if (targets_.populations() != shape.populations) {
        throw InputError("batch: targets name rows for " + std::to_string(targets_.populations()) +
                         " populations, the batch has " + std::to_string(shape.populations));
    }
}

void Batch::check_cost_span(std::span<const float> costs) const {
    if (costs.size() != shape_.chromosome_count()) {
        throw InputError("costs: room for " + std::to_string(costs.size()) + " values given for " +
                         std::to_string(shape_.chromosome_count()) + " chromosomes");
    }
}

void Batch::replace_target_rows(std::span<const std::uint32_t> rows, std::span<const float> values) {
    const std::uint32_t stride = targets_.row_stride();
    if (values.size() != rows.size() * stride) {
        throw InputError("targets: " + std::to_string(values.size()) + " values given for " + std::to_string(rows.size()) +
                         " rows of " + std::to_string(stride));
    }
    for (std::uint32_t row : rows) {
        if (row >= targets_.row_count()) {
            throw InputError("targets: row " + std::to_string(row) + " named, the batch has " +
                             std::to_string(targets_.row_count()));
        }
    }
    for (std::size_t i = 0; i < rows.size(); ++i) {
        std::copy(values.begin() + std::ptrdiff_t(i * stride), values.begin() + std::ptrdiff_t((i + 1) * stride),
                  targets_.rows.begin() + std::ptrdiff_t(std::uint64_t(rows[i]) * stride));
    }
}

std::uint32_t kernel_mating(Mating mating) {
    switch (mating) {
        case Mating::two_point: return kernel::MATING_TWO_POINT;
        case Mating::uniform: return kernel::MATING_UNIFORM;
        case Mating::blend: return kernel::MATING_BLEND;
    }
    throw InputError("unknown mating " + std::to_string(int(mating)));
}

std::uint32_t mutation_threshold(double rate) {
    if (!(rate >= 0.0 && rate <= 1.0)) throw InputError("mutation rate must be in [0, 1], got " + std::to_string(rate));
    return static_cast<std::uint32_t>(std::llround(rate * 16777216.0));   // 2^24
}

std::vector<BredPair> pair_siblings(std::span<const ChildRecord> children) {
    std::vector<BredPair> pairs;
    pairs.reserve(children.size() / 2 + 1);
    for (std::size_t i = 0; i < children.size(); ++i) {
        const ChildRecord& c = children[i];
        const bool second = (c.child_index & 1u) == 1u;
        BredPair pair{c.population, c.chromosome, c.chromosome, c.father, c.mother, c.child_index >> 1, !second, second};
        if (!second && i + 1 < children.size()) {
            const ChildRecord& next = children[i + 1];
            if (next.population == c.population && next.child_index == c.child_index + 1 && next.father == c.father &&
                next.mother == c.mother) {
                pair.second_child = next.chromosome;
                pair.write_second = true;
                ++i;
            }
        }
        pairs.push_back(pair);
    }
    return pairs;
}

void check_ga_parameters(const Batch& batch, const GaParameters& parameters) {
    if (parameters.populations.size() != batch.shape().populations) {
        throw InputError("GA parameters: settings for " + std::to_string(parameters.populations.size()) +
                         " populations given for a batch of " + std::to_string(batch.shape().populations));
    }
    for (const PopulationGaSettings& s : parameters.populations) {
        if (s.mating > Mating::blend) throw InputError("GA parameters: unknown mating " + std::to_string(int(s.mating)));
        if (!(s.blend_rate <= 1.0f)) throw InputError("GA parameters: blend rate above 1");
        const std::uint32_t transforms = batch.targets().transforms;
        if (std::uint64_t(s.gene_range_table) + transforms > parameters.gene_ranges.size()) {
            throw InputError("GA parameters: a gene range table offset lies outside the tables");
        }
        for (std::uint32_t t = 0; t < transforms; ++t) {
            const float range = parameters.gene_ranges[s.gene_range_table + t];
            if (!(range > 0.0f) || !std::isfinite(range)) {
                throw InputError("GA parameters: every gene range must be a positive number");
            }
        }
        if (s.mutation_threshold > mutation_threshold(1.0)) throw InputError("GA parameters: mutation threshold above 2^24");
    }
}

namespace {

// Within one population's children: each slot written once, and no slot written that any child reads as a
// parent. `written` is all false on entry and on return.
void check_population_children(std::span<const ChildRecord> children, std::size_t first_index,
                               std::vector<bool>& written) {
    for (std::size_t i = 0; i < children.size(); ++i) {
        if (written[children[i].chromosome]) {
            for (const ChildRecord& c : children) written[c.chromosome] = false;
            throw InputError("breed: slot (" + std::to_string(children[i].population) + ", " +
                             std::to_string(children[i].chromosome) + ") is named twice (child " +
                             std::to_string(first_index + i) + " and an earlier one); each slot takes one child");
        }
        written[children[i].chromosome] = true;
    }
    std::optional<std::size_t> reader;
    for (std::size_t i = 0; i < children.size() && !reader; ++i) {
        if (written[children[i].father] || written[children[i].mother]) reader = i;
    }
    for (const ChildRecord& c : children) written[c.chromosome] = false;
    if (reader) {
        const ChildRecord& c = children[*reader];
        throw InputError("breed: child " + std::to_string(first_index + *reader) + " of population " +
                         std::to_string(c.population) + " has a parent (" + std::to_string(c.father) + " or " +
                         std::to_string(c.mother) + ") that a child of the same call overwrites; parents must be " +
                         "survivors no child replaces");
    }
}

}  // namespace

void check_children(const Batch& batch, std::span<const ChildRecord> children, std::span<const float> child_costs) {
    if (children.size() != child_costs.size()) {
        throw InputError("breed: room for " + std::to_string(child_costs.size()) + " costs given for " +
                         std::to_string(children.size()) + " children");
    }
    const std::uint32_t n = batch.shape().chromosomes;
    for (std::size_t i = 0; i < children.size(); ++i) {
        const ChildRecord& c = children[i];
        if (c.population >= batch.shape().populations || c.chromosome >= n || c.father >= n || c.mother >= n) {
            throw InputError("breed: child " + std::to_string(i) + " names a chromosome outside the batch");
        }
        if (c.chromosome == c.father || c.chromosome == c.mother) {
            throw InputError("breed: child " + std::to_string(i) + " would overwrite one of its parents");
        }
        if (i > 0 && c.population < children[i - 1].population) {
            throw InputError("breed: children must be grouped by ascending population");
        }
    }
    std::vector<bool> written(n, false);
    for (std::size_t first = 0; first < children.size();) {
        std::size_t end = first + 1;
        while (end < children.size() && children[end].population == children[first].population) ++end;
        check_population_children(children.subspan(first, end - first), first, written);
        first = end;
    }
}

void Batch::check_no_breed_in_flight(const char* call) const {
    for (std::uint32_t half = 0; half < 2; ++half) {
        if (breeds_in_flight_[half].started) {
            throw InputError(std::string(call) + ": half " + std::to_string(half) +
                             " of a breed is in flight; finish_breed it first");
        }
    }
}

namespace {

std::uint64_t next_backend_instance() {
    static std::atomic<std::uint64_t> made{0};
    return ++made;
}

}  // namespace

Backend::Backend() : instance_(next_backend_instance()) {}

std::unique_ptr<Batch> Backend::create_batch(const BatchShape& shape, Targets targets) {
    std::unique_ptr<Batch> batch = make_batch(shape, std::move(targets));
    batch->owner_ = instance_;
    batch->owner_name_ = name();
    return batch;
}

void Backend::check_owned(const Batch& batch) const {
    if (batch.owner_ == instance_) return;
    throw InputError("batch: made by " + (batch.owner_name_ == name() ? "another " + name() + " backend" :
                                          "the " + batch.owner_name_ + " backend") +
                     ", given to this " + name() + " backend; a batch takes calls only from the backend that made it");
}

void Backend::breed(Batch& batch, std::uint32_t generation, std::span<const ChildRecord> children,
                    std::span<float> child_costs) {
    start_breed(batch, 0, generation, children, child_costs);
    finish_breed(batch, 0);
}

void Backend::start_breed(Batch& batch, std::uint32_t half, std::uint32_t generation,
                          std::span<const ChildRecord> children, std::span<float> child_costs) {
    if (half > 1) throw InputError("start_breed: half " + std::to_string(half) + " (0 or 1)");
    check_owned(batch);
    auto& in_flight = batch.breeds_in_flight_;
    if (half == 0) {
        batch.check_no_breed_in_flight("start_breed");
    } else {
        if (in_flight[1].started) throw InputError("start_breed: half 1 is in flight; finish_breed it first");
        if (!in_flight[0].started || in_flight[0].generation != generation) {
            throw InputError("start_breed: half 1 starts only while half 0 of generation " +
                             std::to_string(generation) + " is in flight");
        }
        const std::optional<std::uint32_t> last = in_flight[0].last_population;
        if (last && !children.empty() && children.front().population <= *last) {
            throw InputError("start_breed: half 1's populations must follow half 0's (the last is " +
                             std::to_string(*last) + ")");
        }
    }
    check_children(batch, children, child_costs);
    submit_breed(batch, half, generation, children, child_costs);
    in_flight[half] = {true, generation, children.empty() ? std::nullopt : std::optional(children.back().population)};
}

void Backend::finish_breed(Batch& batch, std::uint32_t half) {
    check_owned(batch);
    if (half > 1 || !batch.breeds_in_flight_[half].started) {
        throw InputError("finish_breed: half " + std::to_string(half) + " is not in flight");
    }
    // Finished even where the wait fails: a lost device leaves nothing in flight.
    batch.breeds_in_flight_[half].started = false;
    complete_breed(batch, half);
}

void check_chromosome(const Batch& batch, std::uint32_t population, std::uint32_t chromosome) {
    if (population >= batch.shape().populations || chromosome >= batch.shape().chromosomes) {
        throw InputError("chromosome (" + std::to_string(population) + ", " + std::to_string(chromosome) +
                         ") lies outside the batch " + batch.shape().to_string());
    }
}

void check_populations(const Batch& batch, std::span<const std::uint32_t> populations, std::span<const float> costs) {
    for (std::size_t i = 0; i < populations.size(); ++i) {
        if (populations[i] >= batch.shape().populations) {
            throw InputError("population " + std::to_string(populations[i]) + " lies outside the batch " +
                             batch.shape().to_string());
        }
        if (i > 0 && populations[i] <= populations[i - 1]) {
            throw InputError("populations to evaluate must ascend, each once: " + std::to_string(populations[i]) +
                             " follows " + std::to_string(populations[i - 1]));
        }
    }
    if (costs.size() != populations.size() * std::uint64_t(batch.shape().chromosomes)) {
        throw InputError("costs: " + std::to_string(costs.size()) + " values for " + std::to_string(populations.size()) +
                         " populations of " + std::to_string(batch.shape().chromosomes));
    }
}

namespace {

// Two writes to one slot would race on a device: each destination may be written once.
void check_distinct_destinations(std::vector<std::uint64_t> slots, const char* what) {
    std::sort(slots.begin(), slots.end());
    if (std::adjacent_find(slots.begin(), slots.end()) != slots.end()) {
        throw InputError(std::string(what) + ": a chromosome is written twice");
    }
}

}  // namespace

void check_migrations(const Batch& batch, std::span<const Migration> migrations) {
    std::vector<std::uint64_t> destinations;
    for (const Migration& m : migrations) {
        check_chromosome(batch, m.from_population, m.from_chromosome);
        check_chromosome(batch, m.to_population, m.to_chromosome);
        const std::vector<std::uint32_t>& rows = batch.targets().row_of_population;
        if (rows[m.from_population] != rows[m.to_population]) {
            throw InputError("migrate: populations " + std::to_string(m.from_population) + " and " +
                             std::to_string(m.to_population) + " learn different targets");
        }
        destinations.push_back(batch.layout().slot(m.to_population, m.to_chromosome));
    }
    check_distinct_destinations(std::move(destinations), "migrate");
}

void check_written_chromosomes(const Batch& batch, std::span<const std::pair<std::uint32_t, std::uint32_t>> which,
                               std::span<const float> genes, std::span<const float> costs) {
    if (genes.size() != which.size() * batch.shape().genes || costs.size() != which.size()) {
        throw InputError("write_chromosomes: " + std::to_string(which.size()) + " chromosomes need " +
                         std::to_string(which.size() * batch.shape().genes) + " genes and as many costs");
    }
    std::vector<std::uint64_t> destinations;
    for (auto [p, c] : which) {
        check_chromosome(batch, p, c);
        destinations.push_back(batch.layout().slot(p, c));
    }
    check_distinct_destinations(std::move(destinations), "write_chromosomes");
}

void check_candidate_round(const Batch& batch, std::uint32_t round) {
    if ((std::uint64_t(round) + 1) * batch.shape().chromosomes > (std::uint64_t(1) << 32)) {
        throw InputError("initial candidates: round " + std::to_string(round) + " of " +
                         std::to_string(batch.shape().chromosomes) + " candidates passes 2^32, the range of a " +
                         "candidate's 32-bit index");
    }
}

std::uint64_t available_host_memory_bytes() {
    const long pages = sysconf(_SC_AVPHYS_PAGES);
    const long page_size = sysconf(_SC_PAGE_SIZE);
    return pages > 0 && page_size > 0 ? std::uint64_t(pages) * std::uint64_t(page_size) : 0;
}

void check_host_memory(std::uint64_t bytes, const std::string& what) {
    constexpr std::uint64_t kHeadroomFixedBytes = std::uint64_t(256) << 20, kHeadroomDivisor = 10;
    const std::uint64_t available = available_host_memory_bytes();
    const std::uint64_t headroom = available / kHeadroomDivisor + kHeadroomFixedBytes;
    if (available && bytes + headroom > available) {
        throw ResourceError(what + " needs " + std::to_string(bytes) + " bytes of host memory; " +
                            std::to_string(available) + " bytes are available, of which " + std::to_string(headroom) +
                            " (a tenth + 256 MiB) stay free as headroom");
    }
}

std::uint64_t batch_bytes(const BatchShape& shape, const Targets& targets, std::uint32_t tile_width) {
    TileLayout layout = TileLayout::of(shape, tile_width);
    return (layout.gene_floats() + layout.slots() + targets.rows.size() + targets.row_of_population.size()) * 4;
}

}  // namespace pe
