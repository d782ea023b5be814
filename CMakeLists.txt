cmake_minimum_required(VERSION 3.25)
project(popengine VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(POPENGINE_NATIVE "Tune the CPU backend for this machine (-march=native)" ON)
option(POPENGINE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(POPENGINE_BUILD_TESTS "Build the GoogleTest suites" ON)
option(POPENGINE_BUILD_BENCH "Build the Google Benchmark suites" ON)

find_package(Vulkan REQUIRED)   # headers only: the loader is opened at run time, so a machine without it still runs the CPU backend
find_package(Threads REQUIRED)
find_package(glm REQUIRED)
find_package(nlohmann_json 3 REQUIRED)   # the result files (host/cli/json.hpp), and the tests that read them
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)

# -ffp-contract=off: lavapipe never fuses a multiply and an add, so C++ must not either for the backends to agree
# bit for bit; -fno-trapping-math lets GCC vectorise the kernels' selects.
# -Wno-missing-field-initializers: Vulkan structs are written {sType} with the rest zeroed on purpose.
set(POPENGINE_CXX_FLAGS -Wall -Wextra -Wpedantic -Wno-missing-field-initializers -ffp-contract=off -fno-trapping-math)
if(POPENGINE_NATIVE)
  list(APPEND POPENGINE_CXX_FLAGS -march=native)
endif()
if(POPENGINE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Shaders: each shaders/*.comp becomes SPIR-V at build time and is embedded in the library as a uint32 array.
# A GLSL error stops the build with glslang's file:line message. The GA's problem shaders (cost, ga_init,
# ga_breed) are compiled once per problem, below.
file(GLOB POPENGINE_SHADERS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/shaders/*.comp)
list(FILTER POPENGINE_SHADERS EXCLUDE REGEX ".*/shaders/(cost|ga_init|ga_breed)\\.comp$")
set(SPIRV_DIR ${CMAKE_BINARY_DIR}/spirv)
file(MAKE_DIRECTORY ${SPIRV_DIR})
set(POPENGINE_SPIRV_SOURCES)
foreach(shader ${POPENGINE_SHADERS})
  get_filename_component(name ${shader} NAME_WE)
  set(header ${SPIRV_DIR}/${name}.spv.h)
  set(source ${SPIRV_DIR}/${name}.spv.cpp)
  add_custom_command(
    OUTPUT ${header}
    COMMAND ${GLSLANG_VALIDATOR} -V --target-env vulkan1.1 -I${CMAKE_SOURCE_DIR}/kernels
            --depfile ${header}.d --vn spirv_${name} -o ${header} ${shader}
    DEPENDS ${shader}
    DEPFILE ${header}.d
    COMMENT "glslang: ${name}.comp -> SPIR-V"
    VERBATIM)
  file(WRITE ${source}.in
    "#include <cstddef>\n#include <cstdint>\n#include <span>\n"
    "namespace pe::spirv {\nextern const std::uint32_t spirv_${name}[];\n#include \"${name}.spv.h\"\n"
    "extern const std::span<const std::uint32_t> ${name};\n"
    "const std::span<const std::uint32_t> ${name}(spirv_${name}, sizeof(spirv_${name}) / sizeof(std::uint32_t));\n}\n")
  configure_file(${source}.in ${source} COPYONLY)
  set_source_files_properties(${source} PROPERTIES OBJECT_DEPENDS ${header})
  list(APPEND POPENGINE_SPIRV_SOURCES ${source})
endforeach()

# The bundled walk (data/, CMU; see data/SOURCES.md) is compiled into the library, so the main job finds it
# wherever the binary runs.
set(BUNDLED_WALK ${CMAKE_SOURCE_DIR}/data/cmu_07_01_walk.bvh)
set(BUNDLED_WALK_SOURCE ${CMAKE_BINARY_DIR}/bundled_walk.cpp)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${BUNDLED_WALK})
file(READ ${BUNDLED_WALK} walk_hex HEX)
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," walk_bytes "${walk_hex}")
file(WRITE ${BUNDLED_WALK_SOURCE}.in
  "#include <string_view>\nnamespace pe::motion {\nnamespace {\nconst unsigned char kWalk[] = {${walk_bytes}};\n}\n"
  "std::string_view bundled_walk_bvh() { return {reinterpret_cast<const char*>(kWalk), sizeof(kWalk)}; }\n}\n")
configure_file(${BUNDLED_WALK_SOURCE}.in ${BUNDLED_WALK_SOURCE} COPYONLY)

file(GLOB POPENGINE_HOST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/host/*.cpp ${CMAKE_SOURCE_DIR}/host/*/*.cpp)
list(FILTER POPENGINE_HOST_SOURCES EXCLUDE REGEX ".*/host/cli/.*")
list(FILTER POPENGINE_HOST_SOURCES EXCLUDE REGEX ".*/host/mpi/.*")   # optional: the MPI block below
list(FILTER POPENGINE_HOST_SOURCES EXCLUDE REGEX ".*/host/backends/(cpu_ga_lanes|kernel_check).cpp")   # the block below
add_library(popengine_lib STATIC ${POPENGINE_HOST_SOURCES} ${POPENGINE_SPIRV_SOURCES} ${BUNDLED_WALK_SOURCE})

# The GA problems' kernels (cmake/popengine_problem.cmake): each compiled into SPIR-V and into the CPU backend's
# lane builds, from kernels/problems/. A user's program adds its own the same way.
set(POPENGINE_KERNEL_DIR ${CMAKE_SOURCE_DIR}/kernels)
set(POPENGINE_SHADER_DIR ${CMAKE_SOURCE_DIR}/shaders)
set(POPENGINE_LANES_SOURCE ${CMAKE_SOURCE_DIR}/host/backends/cpu_ga_lanes.cpp)
set(POPENGINE_LANES_INCLUDE_DIR ${CMAKE_SOURCE_DIR}/host)
set(POPENGINE_KERNEL_CXX_FLAGS ${POPENGINE_CXX_FLAGS})
set(POPENGINE_BUILDING_LIBRARY ON)
include(${CMAKE_SOURCE_DIR}/cmake/popengine_problem.cmake)
foreach(problem ${POPENGINE_BUILTIN_PROBLEMS})
  popengine_add_problem(popengine_lib NAME ${problem} KERNEL ${CMAKE_SOURCE_DIR}/kernels/problems/${problem}.h)
endforeach()
set_target_properties(popengine_lib PROPERTIES OUTPUT_NAME popengine)
target_include_directories(popengine_lib PUBLIC ${CMAKE_SOURCE_DIR}/host ${SPIRV_DIR})
target_compile_definitions(popengine_lib PUBLIC VK_NO_PROTOTYPES GLM_FORCE_XYZW_ONLY)
target_compile_options(popengine_lib PUBLIC ${POPENGINE_CXX_FLAGS})
target_link_libraries(popengine_lib PUBLIC Vulkan::Headers glm::glm nlohmann_json::nlohmann_json Threads::Threads ${CMAKE_DL_LIBS})

# The command line's code (host/cli: flags, output paths, commands and their reports), compiled once into
# popengine_cli for the executable, the Python module and the flags fuzzer. main.cpp, which holds main() and the
# process-wide operator new, is the executable's alone.
file(GLOB POPENGINE_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/host/cli/*.cpp)
list(FILTER POPENGINE_CLI_SOURCES EXCLUDE REGEX ".*/host/cli/main\\.cpp$")
add_library(popengine_cli STATIC ${POPENGINE_CLI_SOURCES})
target_link_libraries(popengine_cli PUBLIC popengine_lib)
add_executable(popengine ${CMAKE_SOURCE_DIR}/host/cli/main.cpp)
target_link_libraries(popengine PRIVATE popengine_cli)

# Islands across machines (host/mpi, docs/design.md "Islands across machines (MPI)"): optional. Without MPI, or
# with -DPOPENGINE_MPI=OFF, nothing here is built and the single-process build is unchanged.
# scripts/install-deps.sh mpi (which scripts/build.sh runs) installs OpenMPI from Debian's packages.
option(POPENGINE_MPI "Build the MPI island exchange" ON)
if(POPENGINE_MPI)
  set(MPI_CXX_SKIP_MPICXX TRUE)   # the C API only: the deprecated MPI-2 C++ bindings are not used
  find_package(MPI COMPONENTS CXX)
endif()
if(POPENGINE_MPI AND MPI_CXX_FOUND)
  file(GLOB POPENGINE_MPI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/host/mpi/*.cpp)
  add_library(popengine_mpi STATIC ${POPENGINE_MPI_SOURCES})
  target_link_libraries(popengine_mpi PUBLIC popengine_lib MPI::MPI_CXX)
  target_compile_definitions(popengine_mpi PUBLIC POPENGINE_HAVE_MPI=1)
  target_link_libraries(popengine_cli PUBLIC popengine_mpi)   # popengine ga --mpi (host/cli/ga.cpp)
  message(STATUS "popengine: MPI island exchange on (${MPIEXEC_EXECUTABLE})")
else()
  message(STATUS "popengine: MPI island exchange off (scripts/install-deps.sh mpi installs OpenMPI)")
endif()

if(POPENGINE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(POPENGINE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
option(POPENGINE_BUILD_PYTHON "Build the Python module (off by itself where pybind11 or Python's headers are missing)" ON)
if(POPENGINE_BUILD_PYTHON)
  add_subdirectory(python)
endif()

option(POPENGINE_FUZZ "Build libFuzzer targets (needs clang)" OFF)
if(POPENGINE_FUZZ)
  add_subdirectory(fuzz)
endif()

include(cmake/install.cmake)   # cmake --install and find_package(popengine): the rules and package config
