// The embedded shaders with their bindings and push constants, as the Vulkan backend dispatches them.
#pragma once
#include <cstddef>
#include <cstdint>

#include "../kernel_math.hpp"
#include "../problem_kernels.hpp"
#include "../vulkan/context.hpp"

namespace pe::spirv {
extern const std::span<const std::uint32_t> philox_fill;
extern const std::span<const std::uint32_t> ga_migrate;
extern const std::span<const std::uint32_t> ql;
}  // namespace pe::spirv

namespace pe::shaders {

// Push constants and dispatch records: kernels/dispatch.h. std430 puts a uvec2 on 8 bytes, GLM on 4: the
// breed's block keeps its uvec2s where both agree.
using kernel::CostPush;
using kernel::GaBreedDispatch;
using kernel::GaBreedPush;
using kernel::GaInitPush;
using kernel::GaMigrateDispatch;
using kernel::PhiloxPush;
static_assert(sizeof(GaBreedPush) == 32 && offsetof(GaBreedPush, costs) == 8 && offsetof(GaBreedPush, first_tile) == 16,
              "ga_breed.comp's push block: two uvec2, four uint");

// A buffer's address as the shaders take it (GL_EXT_buffer_reference_uvec2): low word first.
inline kernel::uvec2 address_words(VkDeviceAddress address) {
    return {std::uint32_t(address), std::uint32_t(address >> 32)};
}

// The workgroups of the shaders that run SLOT_WORKGROUP_SIZE invocations each, for `invocations`.
inline std::uint32_t workgroups_for(std::uint64_t invocations) {
    return std::uint32_t((invocations + kernel::SLOT_WORKGROUP_SIZE - 1) / kernel::SLOT_WORKGROUP_SIZE);
}

// A problem's three GA shaders (problem_kernels.hpp): shaders/cost.comp, ga_init.comp and ga_breed.comp
// compiled with it.
struct ProblemShaders {
    explicit ProblemShaders(const ProblemKernels& problem)
        : cost{"cost.comp", problem.cost, 4, sizeof(CostPush)},
          initial{"ga_init.comp", problem.initial, 7, sizeof(GaInitPush)},
          breed{"ga_breed.comp", problem.breed, 6, sizeof(GaBreedPush)} {}
    vk::Shader cost;
    vk::Shader initial;
    vk::Shader breed;
};
inline const vk::Shader ga_migrate{"ga_migrate.comp", spirv::ga_migrate, 5, 0};
inline const vk::Shader philox_fill{"philox_fill.comp", spirv::philox_fill, 1, sizeof(PhiloxPush)};

}  // namespace pe::shaders
