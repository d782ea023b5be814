find_package(benchmark REQUIRED)

add_executable(popengine_bench ${CMAKE_CURRENT_SOURCE_DIR}/kernels_bench.cpp)
target_link_libraries(popengine_bench PRIVATE popengine_lib benchmark::benchmark)

add_executable(popengine_ql_bench ${CMAKE_CURRENT_SOURCE_DIR}/ql_bench.cpp)
target_link_libraries(popengine_ql_bench PRIVATE popengine_lib benchmark::benchmark)
