# libFuzzer targets (clang only): build and run with scripts/fuzz.sh. The code under test is compiled into each
# target with coverage instrumentation and AddressSanitizer/UndefinedBehaviorSanitizer.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "POPENGINE_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++-14")
endif()

set(POPENGINE_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
# The same for a library the targets link: coverage and the sanitizers without libFuzzer's main().
set(POPENGINE_FUZZ_LIBRARY_FLAGS -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer -g)

add_executable(bvh_fuzz bvh_fuzz.cpp ${CMAKE_SOURCE_DIR}/host/motion/bvh.cpp)
target_include_directories(bvh_fuzz PRIVATE ${CMAKE_SOURCE_DIR}/host)
target_link_libraries(bvh_fuzz PRIVATE glm::glm)
target_compile_options(bvh_fuzz PRIVATE -Wall -Wextra -Wpedantic ${POPENGINE_FUZZ_FLAGS})
target_link_options(bvh_fuzz PRIVATE ${POPENGINE_FUZZ_FLAGS})

# The command line: popengine_cli, where the flag parsing and config building live, is instrumented in a fuzz
# build; the rest of the library (reached only after parsing succeeds, never by this target) is linked as built.
target_compile_options(popengine_cli PRIVATE ${POPENGINE_FUZZ_LIBRARY_FLAGS})
target_link_options(popengine_cli INTERFACE -fsanitize=address,undefined)   # the popengine executable's link
add_executable(flags_fuzz flags_fuzz.cpp)
target_link_libraries(flags_fuzz PRIVATE popengine_cli)
target_compile_options(flags_fuzz PRIVATE ${POPENGINE_FUZZ_FLAGS})
target_link_options(flags_fuzz PRIVATE ${POPENGINE_FUZZ_FLAGS})
