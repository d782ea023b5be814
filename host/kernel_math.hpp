// The C++ face of kernels/: the same source the shaders include, compiled against GLM so the CPU backend runs
// the identical math. Built with -ffp-contract=off, as lavapipe never fuses a multiply and an add.
#pragma once
#include <cstdint>

#include <glm/glm.hpp>

// GLSL has no `inline`: internal linkage keeps each translation unit's copy of the kernel functions private.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
namespace pe::kernel {
namespace {
using namespace glm;
#include "../kernels/common.h"
#include "../kernels/philox.h"
#include "../kernels/cost.h"
#include "../kernels/layout.h"
#include "../kernels/ql.h"
#include "../kernels/ga.h"
}  // namespace
}  // namespace pe::kernel
#pragma GCC diagnostic pop
