#include "batch.hpp"

#include <algorithm>
#include <bit>
#include <numeric>

#include "errors.hpp"
#include "name_table.hpp"

namespace pe {

namespace {

constexpr NameTable<CostKind, 2> kCostKinds{{{CostKind::mean_absolute, "mae"}, {CostKind::root_mean_square, "rmse"}}};

}  // namespace

CostKind parse_cost_kind(const std::string& name) { return parse_name(kCostKinds, name, "cost"); }
std::string to_string(CostKind kind) { return name_of(kCostKinds, kind); }

void Targets::validate() const {
    if (!problem) throw InputError("targets: no problem kernels");
    if (problem == &problems::walk() && row_stride() != transforms + genes) {
        throw InputError("targets: the walk's rows hold " + std::to_string(transforms + genes) +
                         " values (base pose, then originals), not " + std::to_string(row_stride()));
    }
    if (transforms == 0 || transforms > 64) {
        throw InputError("targets: the number of transforms per frame must be in [1, 64], got " + std::to_string(transforms));
    }
    if (genes == 0) throw InputError("targets: genes per chromosome must be at least 1 (G = 0 given)");
    if (genes % transforms != 0) {
        throw InputError("targets: genes per chromosome (" + std::to_string(genes) +
                         ") must be a whole number of frames of " + std::to_string(transforms) + " transforms");
    }
    if (rows.empty() || rows.size() % row_stride() != 0) {
        throw InputError("targets: " + std::to_string(rows.size()) + " values do not make whole rows of " +
                         std::to_string(row_stride()));
    }
    for (std::uint32_t row : row_of_population) {
        if (row >= row_count()) {
            throw InputError("targets: a population names row " + std::to_string(row) + " of " +
                             std::to_string(row_count()));
        }
    }
}

void BatchShape::validate() const {
    if (populations == 0) throw InputError("batch: the number of populations must be at least 1");
    if (chromosomes == 0) throw InputError("batch: the population size must be at least 1");
    if (genes == 0) throw InputError("batch: genes per chromosome must be at least 1 (G = 0 given)");
}

std::string BatchShape::to_string() const {
    return std::to_string(populations) + " x " + std::to_string(chromosomes) + " x " + std::to_string(genes);
}

TileLayout TileLayout::of(const BatchShape& shape, std::uint32_t tile_width) {
    shape.validate();
    TileLayout layout;
    // 64 lanes fill a GPU's workgroup; small populations get narrower tiles so padding stays under half.
    layout.tile_width = tile_width ? tile_width : std::clamp<std::uint32_t>(std::bit_ceil(shape.chromosomes), 8u, 64u);
    layout.tiles_per_population = (shape.chromosomes + layout.tile_width - 1) / layout.tile_width;
    layout.tile_count = std::uint64_t(shape.populations) * layout.tiles_per_population;
    layout.genes = shape.genes;
    return layout;
}

std::vector<float> to_tile_order(const BatchShape& shape, const TileLayout& layout, std::span<const float> chromosome_major) {
    if (chromosome_major.size() != shape.chromosome_count() * shape.genes) {
        throw InputError("genes: " + std::to_string(chromosome_major.size()) + " values given for a batch of " +
                         shape.to_string());
    }
    std::vector<float> tiled(layout.gene_floats(), 0.0f);
    std::uint64_t source = 0;
    for (std::uint32_t p = 0; p < shape.populations; ++p)
        for (std::uint32_t c = 0; c < shape.chromosomes; ++c)
            for (std::uint32_t g = 0; g < shape.genes; ++g) tiled[layout.gene(p, c, g)] = chromosome_major[source++];
    return tiled;
}

std::vector<float> from_tile_order(const BatchShape& shape, const TileLayout& layout, std::span<const float> tiled) {
    std::vector<float> out(shape.chromosome_count() * shape.genes);
    std::uint64_t target = 0;
    for (std::uint32_t p = 0; p < shape.populations; ++p)
        for (std::uint32_t c = 0; c < shape.chromosomes; ++c)
            for (std::uint32_t g = 0; g < shape.genes; ++g) out[target++] = tiled[layout.gene(p, c, g)];
    return out;
}

void slots_to_chromosome_major(const BatchShape& shape, const TileLayout& layout, std::span<const float> slots,
                               std::span<float> out) {
    std::vector<std::uint32_t> every(shape.populations);
    std::iota(every.begin(), every.end(), 0u);
    slots_to_chromosome_major(layout, shape.chromosomes, slots, every, out);
}

void slots_to_chromosome_major(const TileLayout& layout, std::uint32_t chromosomes, std::span<const float> slots,
                               std::span<const std::uint32_t> populations, std::span<float> out) {
    std::uint64_t target = 0;
    for (std::uint32_t p : populations)
        for (std::uint32_t c = 0; c < chromosomes; ++c) out[target++] = slots[layout.slot(p, c)];
}

}  // namespace pe
