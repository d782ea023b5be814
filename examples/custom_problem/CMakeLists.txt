# A program using an installed popengine: it compiles its own GA problem (shifted_sphere.h) for both backends
# and runs it. Build against an install prefix P:
#     cmake -S examples/custom_problem -B build-example -DCMAKE_PREFIX_PATH=P && cmake --build build-example
cmake_minimum_required(VERSION 3.25)
project(custom_problem LANGUAGES CXX)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(popengine REQUIRED)

add_executable(custom_problem main.cpp)
target_link_libraries(custom_problem PRIVATE popengine::popengine)
# Gives custom_problem the kernels of shifted_sphere.h and the header popengine_problems/shifted_sphere.hpp.
popengine_add_problem(custom_problem NAME shifted_sphere KERNEL shifted_sphere.h)
