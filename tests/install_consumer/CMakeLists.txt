# Install.ConsumerNamesDoNotCollide: a program against an installed popengine whose own headers share the short
# names of popengine's (include/: backend.hpp, errors.hpp, ga.hpp, thread_pool.hpp) and come first on its include
# path. It includes every installed header and builds a problem of its own; the build fails if any of
# popengine's includes, the generated problem files' or the lane builds' finds one of the program's headers.
# Configured by install_check.cmake (STEP consumer) with -DCMAKE_PREFIX_PATH=<prefix>.
cmake_minimum_required(VERSION 3.25)
project(install_consumer LANGUAGES CXX)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(POPENGINE_HOST_LANES_ONLY ON)   # one lane build shows its include path as well as three

find_package(popengine REQUIRED OPTIONAL_COMPONENTS mpi)

# For every other name an installed header or kernel could be included by, as it is or by its file name, a
# header of the program's that stops the build, naming itself. Also those the generated problem files include.
set(decoys ${CMAKE_CURRENT_BINARY_DIR}/decoys)
file(REMOVE_RECURSE ${decoys})
file(GLOB_RECURSE headers RELATIVE ${POPENGINE_LANES_INCLUDE_DIR} ${POPENGINE_LANES_INCLUDE_DIR}/*.hpp)
file(GLOB_RECURSE kernels RELATIVE ${POPENGINE_KERNEL_DIR} ${POPENGINE_KERNEL_DIR}/*.h)
set(names popengine_problem.h cost.spv.h ga_init.spv.h ga_breed.spv.h)
foreach(header ${headers} ${kernels})
  get_filename_component(file_name ${header} NAME)
  list(APPEND names ${header} ${file_name})
endforeach()
list(REMOVE_DUPLICATES names)
file(GLOB own RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR}/include/*)
list(REMOVE_ITEM names ${own})
foreach(name ${names})
  file(WRITE ${decoys}/${name} "#error \"popengine included the program's own ${name}\"\n")
endforeach()
# main.cpp includes every installed header first, as a program does: <popengine/...>.
set(includes)
foreach(header ${headers})
  string(APPEND includes "#include <popengine/${header}>\n")
endforeach()
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/generated/every_popengine_header.hpp CONTENT "${includes}")
# Folder-wide, so the lane builds popengine_add_problem() adds here would see them too.
include_directories(include ${decoys} ${CMAKE_CURRENT_BINARY_DIR}/generated)

add_executable(install_consumer main.cpp)
target_link_libraries(install_consumer PRIVATE popengine::popengine)
if(TARGET popengine::mpi)   # its headers are installed, and so included, only then
  target_link_libraries(install_consumer PRIVATE popengine::mpi)
endif()
popengine_add_problem(install_consumer NAME probe
                      KERNEL ${CMAKE_CURRENT_SOURCE_DIR}/../../examples/custom_problem/shifted_sphere.h)
