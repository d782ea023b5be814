// A batch: P independent populations of N chromosomes of G genes, each population measured against one row of
// targets. The unit of work of both backends.
#pragma once
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "problem_kernels.hpp"

namespace pe {

enum class CostKind : std::uint32_t { mean_absolute = 0, root_mean_square = 1 };

CostKind parse_cost_kind(const std::string& name);
std::string to_string(CostKind kind);

// What chromosomes are measured against: a problem's cost kernel (problem_kernels.hpp) and, per population, a
// row of the data it reads.
// The walk (the default): a chromosome's genes are increments over frames of `transforms` values each: learnt
// value (frame f, transform t) = base[t] + the sum of the chromosome's increments of t up to frame f. Whole
// motion: one chromosome holds every frame (G = F * T). Clustered: G = T, one frame, and base is the pose the
// cluster starts from. A row holds the `transforms` base values, then the `genes` originals.
// Other problems: transforms = 1, rows of row_floats values each.
struct Targets {
    const ProblemKernels* problem = &problems::walk();
    std::uint32_t transforms = 0;
    std::uint32_t genes = 0;
    std::uint32_t row_floats = 0;                  // per row; 0: the walk's transforms + genes
    std::vector<float> rows;
    std::vector<std::uint32_t> row_of_population;  // one per population
    CostKind cost = CostKind::mean_absolute;       // the walk's

    std::uint32_t row_stride() const { return row_floats ? row_floats : transforms + genes; }
    std::uint64_t row_count() const { return row_stride() ? rows.size() / row_stride() : 0; }
    std::uint32_t populations() const { return static_cast<std::uint32_t>(row_of_population.size()); }
    // Throws InputError naming what is inconsistent.
    void validate() const;
};

struct BatchShape {
    std::uint32_t populations = 0;
    std::uint32_t chromosomes = 0;   // per population
    std::uint32_t genes = 0;         // per chromosome
    std::uint64_t chromosome_count() const { return std::uint64_t(populations) * chromosomes; }
    // Throws InputError for a zero size.
    void validate() const;
    std::string to_string() const;
};

// The tile order of kernels/layout.h seen from the host: which slot and which float a gene occupies.
struct TileLayout {
    std::uint32_t tile_width = 0;
    std::uint32_t tiles_per_population = 0;
    std::uint64_t tile_count = 0;
    std::uint32_t genes = 0;

    // tile_width 0: the GPU width, 8 to 64 lanes by population size; 1: chromosome-major, each chromosome's
    // genes contiguous (the CPU backend's, whose children read random parents gene after gene).
    static TileLayout of(const BatchShape& shape, std::uint32_t tile_width = 0);
    std::uint64_t slots() const { return tile_count * tile_width; }
    std::uint64_t gene_floats() const { return slots() * genes; }
    std::uint64_t tile_floats() const { return std::uint64_t(tile_width) * genes; }
    std::uint64_t slot(std::uint32_t population, std::uint32_t chromosome) const {
        return (std::uint64_t(population) * tiles_per_population + chromosome / tile_width) * tile_width +
               chromosome % tile_width;
    }
    std::uint64_t gene(std::uint32_t population, std::uint32_t chromosome, std::uint32_t g) const {
        std::uint64_t tile = std::uint64_t(population) * tiles_per_population + chromosome / tile_width;
        return (tile * genes + g) * tile_width + chromosome % tile_width;
    }
};

// Converts chromosome-major genes ([population][chromosome][gene]) to tile order and back; padding lanes are 0.
std::vector<float> to_tile_order(const BatchShape& shape, const TileLayout& layout, std::span<const float> chromosome_major);
std::vector<float> from_tile_order(const BatchShape& shape, const TileLayout& layout, std::span<const float> tiled);
// Per-chromosome values (costs) from tile order to [population][chromosome].
void slots_to_chromosome_major(const BatchShape& shape, const TileLayout& layout, std::span<const float> slots,
                               std::span<float> out);
// The same for the named populations only: out[i][chromosome] is population populations[i]'s.
void slots_to_chromosome_major(const TileLayout& layout, std::uint32_t chromosomes, std::span<const float> slots,
                               std::span<const std::uint32_t> populations, std::span<float> out);

}  // namespace pe
