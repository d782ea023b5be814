find_package(benchmark REQUIRED)

add_executable(popengine_bench ${CMAKE_CURRENT_SOURCE_DIR}/kernels_bench.cpp)
target_link_libraries(popengine_bench PRIVATE popengine_lib benchmark::benchmark)

add_executable(popengine_ql_bench ${CMAKE_CURRENT_SOURCE_DIR}/ql_bench.cpp)
target_link_libraries(popengine_ql_bench PRIVATE popengine_lib benchmark::benchmark)

# The whole-run benchmark and the paper's experiments. Its peers are optional: the plain C++ GA loop is always
# built; pagmo2 (Debian's libpagmo-dev, scripts/install-deps.sh bench) only where it is found, so the core build
# never needs it.
find_package(Threads REQUIRED)
find_package(Pagmo QUIET)
option(POPENGINE_BENCH_PAGMO "Measure pagmo2's sga beside popengine in popengine_experiments" ${Pagmo_FOUND})

add_executable(popengine_experiments
    ${CMAKE_CURRENT_SOURCE_DIR}/experiments.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/measure.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/steps_analysis.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/peers.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/stream.cpp)
target_link_libraries(popengine_experiments PRIVATE popengine_lib Threads::Threads)
if(POPENGINE_BENCH_PAGMO)
    if(NOT Pagmo_FOUND)
        message(FATAL_ERROR "POPENGINE_BENCH_PAGMO is ON but pagmo2 was not found (scripts/install-deps.sh bench)")
    endif()
    target_sources(popengine_experiments PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/pagmo_peer.cpp)
    target_compile_definitions(popengine_experiments PRIVATE POPENGINE_BENCH_PAGMO=1)
    target_link_libraries(popengine_experiments PRIVATE Pagmo::pagmo)
endif()

# The generation loop's throughput on both backends beside the plain C++ loop and the memory roofline.
add_executable(popengine_throughput
    ${CMAKE_CURRENT_SOURCE_DIR}/throughput.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/measure.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/peers.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/stream.cpp)
target_link_libraries(popengine_throughput PRIVATE popengine_lib Threads::Threads)
target_compile_definitions(popengine_throughput PRIVATE POPENGINE_ARRAY_PEER="${CMAKE_CURRENT_SOURCE_DIR}/array_peer.py")
