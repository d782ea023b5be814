# `cmake --install`: the libraries, headers, kernel sources and CLI, and a package config so that a consumer's
# find_package(popengine) gets popengine::popengine (and popengine::mpi where MPI was built) with every usage
# requirement, plus popengine_add_problem() to compile its own cost kernels. Included at the end of the top-level
# CMakeLists.txt, after every target exists. examples/custom_problem is the consumer CI builds against it.
#
# Installed layout (<prefix>/...):
#   include/popengine/popengine/  host/**/*.hpp but cli/: <popengine/ga/engine.hpp> resolves from include/popengine,
#                                 the one folder on a consumer's include path. The headers include each other
#                                 relative to themselves ("../backend.hpp"), which a quoted include finds before
#                                 any include path, so a consumer's own backend.hpp cannot stand in for ours
#   include/popengine/kernels/    kernels/**/*.h: host/kernel_math.hpp includes them as "../kernels/x.h", relative
#                                 to itself, so they sit beside the header root as in the source tree
#   share/popengine/shaders/      shaders/*.comp, for the problems' SPIR-V
#   share/popengine/backends/     host/backends/cpu_ga_lanes.cpp and kernel_check.cpp, for the problems' CPU lane
#                                 builds and the check of their kernels before them
#   lib/cmake/popengine/          the package config, its version file, the exported targets, popengine_problem.cmake
#                                 and the glslang wrapper it runs (popengine_glslang.cmake)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(POPENGINE_INSTALL_INCLUDE_ROOT ${CMAKE_INSTALL_INCLUDEDIR}/popengine)
set(POPENGINE_INSTALL_DATA_DIR ${CMAKE_INSTALL_DATADIR}/popengine)
set(POPENGINE_INSTALL_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/popengine)

# Wraps every entry of a target's interface property in $<BUILD_INTERFACE:...>, so the build tree keeps exactly
# what CMakeLists.txt gave it, and appends the installed replacements.
function(popengine_split_interface target property)
  get_target_property(build_values ${target} ${property})
  if(NOT build_values)
    set(build_values)
  endif()
  list(TRANSFORM build_values PREPEND "$<BUILD_INTERFACE:")
  list(TRANSFORM build_values APPEND ">")
  set(install_values ${ARGN})
  list(TRANSFORM install_values PREPEND "$<INSTALL_INTERFACE:")
  list(TRANSFORM install_values APPEND ">")
  set_property(TARGET ${target} PROPERTY ${property} ${build_values} ${install_values})
endfunction()

# The source and build-tree include dirs cannot be exported; installed, the include root of the layout above.
popengine_split_interface(popengine_lib INTERFACE_INCLUDE_DIRECTORIES ${POPENGINE_INSTALL_INCLUDE_ROOT})
# Installed, a consumer gets only the flags that define the kernels' arithmetic, which its own inline kernel code
# and problem kernels must share for the backends to agree bit for bit (part of CMakeLists.txt's
# POPENGINE_CXX_FLAGS). Not our warnings, and not -march=native: that is how this library was built for its
# machine, and each consumer chooses its own target (the lane builds select their instruction sets themselves).
set(POPENGINE_INSTALLED_KERNEL_FLAGS -ffp-contract=off -fno-trapping-math)
popengine_split_interface(popengine_lib INTERFACE_COMPILE_OPTIONS ${POPENGINE_INSTALLED_KERNEL_FLAGS})
target_compile_features(popengine_lib INTERFACE cxx_std_20)   # the headers are C++20 (std::span, ...)

set_target_properties(popengine_lib PROPERTIES EXPORT_NAME popengine)
install(TARGETS popengine_lib EXPORT popengineTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
set(POPENGINE_INSTALLS_MPI OFF)
if(TARGET popengine_mpi)
  set(POPENGINE_INSTALLS_MPI ON)
  set_target_properties(popengine_mpi PROPERTIES EXPORT_NAME mpi)
  # An export of its own, loaded only for COMPONENTS mpi: other consumers need no MPI installed.
  install(TARGETS popengine_mpi EXPORT popengineMpiTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(EXPORT popengineMpiTargets NAMESPACE popengine:: DESTINATION ${POPENGINE_INSTALL_CMAKE_DIR})
endif()
install(TARGETS popengine RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# host/mpi/ includes <mpi.h>: installed only with the library that needs it.
set(POPENGINE_HEADER_EXCLUDES PATTERN cli EXCLUDE)
if(NOT POPENGINE_INSTALLS_MPI)
  list(APPEND POPENGINE_HEADER_EXCLUDES PATTERN mpi EXCLUDE)
endif()
install(DIRECTORY ${PROJECT_SOURCE_DIR}/host/ DESTINATION ${POPENGINE_INSTALL_INCLUDE_ROOT}/popengine
        FILES_MATCHING PATTERN "*.hpp" ${POPENGINE_HEADER_EXCLUDES})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/kernels/ DESTINATION ${POPENGINE_INSTALL_INCLUDE_ROOT}/kernels
        FILES_MATCHING PATTERN "*.h")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/shaders/ DESTINATION ${POPENGINE_INSTALL_DATA_DIR}/shaders
        FILES_MATCHING PATTERN "*.comp")
install(FILES ${PROJECT_SOURCE_DIR}/host/backends/cpu_ga_lanes.cpp ${PROJECT_SOURCE_DIR}/host/backends/kernel_check.cpp
        DESTINATION ${POPENGINE_INSTALL_DATA_DIR}/backends)

install(EXPORT popengineTargets NAMESPACE popengine:: DESTINATION ${POPENGINE_INSTALL_CMAKE_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/popengineConfig.cmake.in
  ${PROJECT_BINARY_DIR}/popengineConfig.cmake
  INSTALL_DESTINATION ${POPENGINE_INSTALL_CMAKE_DIR}
  PATH_VARS POPENGINE_INSTALL_INCLUDE_ROOT POPENGINE_INSTALL_DATA_DIR)
# Before 1.0 a minor version may change the API, so only the same major.minor is compatible.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/popengineConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/popengineConfig.cmake ${PROJECT_BINARY_DIR}/popengineConfigVersion.cmake
              ${PROJECT_SOURCE_DIR}/cmake/popengine_problem.cmake ${PROJECT_SOURCE_DIR}/cmake/popengine_glslang.cmake
        DESTINATION ${POPENGINE_INSTALL_CMAKE_DIR})
