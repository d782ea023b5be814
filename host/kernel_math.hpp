// The C++ face of kernels/: the same source the shaders include, compiled against GLM so the CPU backend runs
// the identical math. Built with -ffp-contract=off, as lavapipe never fuses a multiply and an add.
#pragma once
#include <cstdint>

#include <glm/glm.hpp>

namespace pe::kernel {
using namespace glm;
#include "../kernels/common.h"
#include "../kernels/philox.h"
#include "../kernels/layout.h"
#include "../kernels/dispatch.h"
#include "../kernels/ql.h"
#include "../kernels/ga.h"
}  // namespace pe::kernel
