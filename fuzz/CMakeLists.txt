# libFuzzer targets (clang only): build with scripts/fuzz.sh. The code under test is compiled into each target
# with coverage instrumentation and AddressSanitizer/UndefinedBehaviorSanitizer, not linked from popengine_lib.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "POPENGINE_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++-14")
endif()

set(POPENGINE_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)

add_executable(bvh_fuzz bvh_fuzz.cpp ${CMAKE_SOURCE_DIR}/host/motion/bvh.cpp)
target_include_directories(bvh_fuzz PRIVATE ${CMAKE_SOURCE_DIR}/host)
target_link_libraries(bvh_fuzz PRIVATE glm::glm)
target_compile_options(bvh_fuzz PRIVATE -Wall -Wextra -Wpedantic ${POPENGINE_FUZZ_FLAGS})
target_link_options(bvh_fuzz PRIVATE ${POPENGINE_FUZZ_FLAGS})
