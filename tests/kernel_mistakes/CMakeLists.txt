# The consumer Kernels.MistakesFailEarly builds (kernel_mistakes_check.cmake): one problem, KERNEL, compiled by
# popengine_add_problem from the source tree, as popengine's own CMakeLists.txt does for its problems.
cmake_minimum_required(VERSION 3.25)
project(kernel_mistakes LANGUAGES CXX)

find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)
set(POPENGINE_KERNEL_DIR ${POPENGINE_SOURCE_DIR}/kernels)
set(POPENGINE_SHADER_DIR ${POPENGINE_SOURCE_DIR}/shaders)
set(POPENGINE_LANES_SOURCE ${POPENGINE_SOURCE_DIR}/host/backends/cpu_ga_lanes.cpp)
set(POPENGINE_LANES_INCLUDE_DIR ${POPENGINE_SOURCE_DIR}/host)
set(POPENGINE_KERNEL_CXX_FLAGS -ffp-contract=off -fno-trapping-math)
include(${POPENGINE_SOURCE_DIR}/cmake/popengine_problem.cmake)

add_library(kernel_mistake STATIC)
popengine_add_problem(kernel_mistake NAME kernel_mistake KERNEL ${KERNEL})
