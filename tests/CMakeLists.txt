find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(popengine_tests ${TEST_SOURCES})
target_link_libraries(popengine_tests PRIVATE popengine_lib GTest::gtest)
target_compile_definitions(popengine_tests PRIVATE POPENGINE_CLI="$<TARGET_FILE:popengine>")
target_compile_definitions(popengine_tests PRIVATE POPENGINE_DATA_DIR="${CMAKE_SOURCE_DIR}/data" POPENGINE_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
add_dependencies(popengine_tests popengine)

# Every test runs with the Khronos validation layer (synchronization validation included) and fails on any
# message; lavapipe runs its shaders on the test's own thread, so ctest -j2 keeps both cores busy.
gtest_discover_tests(popengine_tests
  PROPERTIES ENVIRONMENT "POPENGINE_VALIDATION=1;LP_NUM_THREADS=0"
  DISCOVERY_TIMEOUT 60)
