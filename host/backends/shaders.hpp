// The embedded shaders with their bindings and push constants, as the Vulkan backend dispatches them.
#pragma once
#include <cstdint>

#include "problem_kernels.hpp"
#include "vulkan/context.hpp"

namespace pe::spirv {
extern const std::span<const std::uint32_t> philox_fill;
extern const std::span<const std::uint32_t> ga_migrate;
extern const std::span<const std::uint32_t> ql;
}  // namespace pe::spirv

namespace pe::shaders {

// Push constants, laid out as the shaders declare them (std430: scalars packed in order).
struct CostPush {
    std::uint32_t first_tile;
    std::uint32_t tiles_per_population;
    std::uint32_t chromosomes;
    std::uint32_t begin_tile, end_tile;
};

struct PhiloxPush {
    std::uint32_t key_low, key_high;
    std::uint32_t first;
    std::uint32_t stream_a, stream_b, stream_c;
    std::uint32_t blocks;
};

struct GaInitPush {
    std::uint32_t first_tile;
    std::uint32_t tiles_per_population;
    std::uint32_t chromosomes;
    std::uint32_t round;
    std::uint32_t key_low, key_high;
    std::uint32_t tiles;
};
// cost.comp's and ga_init.comp's: one invocation per slot.
inline constexpr std::uint32_t kSlotWorkgroupSize = 64;

struct GaBreedPush {
    VkDeviceAddress genes;   // the segment's
    VkDeviceAddress costs;   // of the segment's first slot
    std::uint32_t first_tile;
    std::uint32_t tiles_per_population;
    std::uint32_t key_low, key_high;
};

static_assert(sizeof(GaBreedPush) == 32, "ga_breed.comp's push block: two uvec2, four uint");

// ga_breed.comp's Dispatch block: an indirect dispatch followed by what the shader reads.
struct GaBreedDispatch {
    std::uint32_t workgroups[3];
    std::uint32_t pair_count;
    std::uint32_t generation;
    std::uint32_t first_pair;   // of the chunk's records: a breed's second half follows its first
};

// ga_migrate.comp's Dispatch block.
struct GaMigrateDispatch {
    std::uint32_t workgroups[3];
    std::uint32_t move_count;
};
inline constexpr std::uint32_t kMigrateWorkgroupSize = 64;

// A problem's three GA shaders (problem_kernels.hpp): shaders/cost.comp, ga_init.comp and ga_breed.comp
// compiled with it.
struct ProblemShaders {
    explicit ProblemShaders(const ProblemKernels& problem)
        : cost{"cost.comp", problem.cost, 4, sizeof(CostPush)},
          initial{"ga_init.comp", problem.initial, 7, sizeof(GaInitPush)},
          breed{"ga_breed.comp", problem.breed, 7, sizeof(GaBreedPush)} {}
    vk::Shader cost;
    vk::Shader initial;
    vk::Shader breed;
};
inline const vk::Shader ga_migrate{"ga_migrate.comp", spirv::ga_migrate, 5, 0};
inline const vk::Shader philox_fill{"philox_fill.comp", spirv::philox_fill, 1, sizeof(PhiloxPush)};

}  // namespace pe::shaders
