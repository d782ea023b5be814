find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER TEST_SOURCES EXCLUDE REGEX ".*/mpi_exchange_[a-z]+\\.cpp")   # the MPI block below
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

# The MPI island exchange, only when CMake found MPI (top-level CMakeLists.txt): unit tests in one process, then
# 2-rank jobs on loopback under mpirun. --allow-run-as-root and the OMPI_ variables: CI runs as root.
if(TARGET popengine_mpi)
  add_executable(popengine_mpi_tests mpi_exchange_test.cpp)
  target_link_libraries(popengine_mpi_tests PRIVATE popengine_mpi GTest::gtest_main)
  gtest_discover_tests(popengine_mpi_tests
    PROPERTIES ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1" TIMEOUT 60
    DISCOVERY_TIMEOUT 60)
  add_executable(popengine_mpi_exchange_check mpi_exchange_main.cpp)
  target_link_libraries(popengine_mpi_exchange_check PRIVATE popengine_mpi)
  set(MPI_TWO_RANKS ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 --oversubscribe --allow-run-as-root
      $<TARGET_FILE:popengine_mpi_exchange_check>)
  add_test(NAME MpiExchange.TwoRanks COMMAND ${CMAKE_COMMAND} -DEXPECT=deterministic -P
           ${CMAKE_CURRENT_SOURCE_DIR}/mpi_run_check.cmake -- ${MPI_TWO_RANKS} exchange)
  add_test(NAME MpiExchange.DeadRankFailsWithinTimeout COMMAND ${CMAKE_COMMAND} -DEXPECT=failure
           "-DREGEX=rank 0: no migrants from rank 1 after 2 s .generation 10.. a peer rank has died or is stuck"
           -DMAX_SECONDS=20 -P ${CMAKE_CURRENT_SOURCE_DIR}/mpi_run_check.cmake -- ${MPI_TWO_RANKS} dead)
  add_test(NAME MpiGa.IslandsOverTwoRanksAreDeterministic COMMAND ${CMAKE_COMMAND} -DEXPECT=deterministic -P
           ${CMAKE_CURRENT_SOURCE_DIR}/mpi_run_check.cmake -- ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2
           --oversubscribe --allow-run-as-root $<TARGET_FILE:popengine> ga --islands 4 --mpi --backend cpu --seed 7
           --mi 30 --ac 0 --migration-period 5 --migrants 2 --out ${CMAKE_CURRENT_BINARY_DIR}/mpi_ga.json)
  set_tests_properties(MpiGa.IslandsOverTwoRanksAreDeterministic PROPERTIES
    ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1" TIMEOUT 120
    FAIL_REGULAR_EXPRESSION " 0 received")   # migrants must arrive on both ranks
  # Each rank checkpoints and resumes its own islands (--checkpoint F writes F.rankR), to the same digests.
  add_test(NAME MpiGa.EachRankResumesFromItsOwnCheckpoint COMMAND ${CMAKE_COMMAND} -DK=10
           -DOUT=${CMAKE_CURRENT_BINARY_DIR}/mpi_resume -P ${CMAKE_CURRENT_SOURCE_DIR}/mpi_resume_check.cmake --
           ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 --oversubscribe --allow-run-as-root $<TARGET_FILE:popengine>
           ga --islands 4 --mpi --backend cpu --seed 7 --ac 0 --migration-period 5 --migrants 2)
  set_tests_properties(MpiGa.EachRankResumesFromItsOwnCheckpoint PROPERTIES
    ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1" TIMEOUT 120)
  # Only the dead-rank job gets a short timeout: on a loaded machine healthy ranks may start seconds apart.
  set_tests_properties(MpiExchange.TwoRanks PROPERTIES
    ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1" TIMEOUT 120)
  set_tests_properties(MpiExchange.DeadRankFailsWithinTimeout PROPERTIES
    ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;POPENGINE_MPI_TIMEOUT_S=2" TIMEOUT 60)
endif()

# What a library user does (install_check.cmake): cmake --install into a prefix (Install.Prefix, the fixture the
# other two share), then examples/custom_problem built against it with find_package(popengine) and run on both
# backends, and tests/install_consumer, whose own headers share popengine's short names. COST: the example is the
# longest test (it compiles its problem's lane kernels three times), so ctest starts it first, beside the suites.
# Not in sanitizer builds: the installed library needs the sanitizer runtimes, which an installed consumer
# does not link.
if(NOT POPENGINE_SANITIZE)
  set(install_check ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
                    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_check)
  set(install_script ${CMAKE_CURRENT_SOURCE_DIR}/install_check.cmake)
  add_test(NAME Install.Prefix COMMAND ${install_check} -DSTEP=install -P ${install_script})
  add_test(NAME Install.ExampleBuildsAndRuns COMMAND ${install_check} -DSTEP=example -DBACKENDS=cpu,vulkan
           -P ${install_script})
  add_test(NAME Install.ConsumerNamesDoNotCollide COMMAND ${install_check} -DSTEP=consumer -P ${install_script})
  # Python.install installs this build tree too: one at a time (install_manifest.txt).
  set_tests_properties(Install.Prefix PROPERTIES FIXTURES_SETUP popengine_prefix RESOURCE_LOCK build_install
                       COST 1000 TIMEOUT 120)
  set_tests_properties(Install.ExampleBuildsAndRuns PROPERTIES FIXTURES_REQUIRED popengine_prefix TIMEOUT 600
                       COST 1000 ENVIRONMENT "LP_NUM_THREADS=0")
  set_tests_properties(Install.ConsumerNamesDoNotCollide PROPERTIES FIXTURES_REQUIRED popengine_prefix
                       TIMEOUT 300)
endif()

# A kernel's usual mistakes fail its build, naming the fix, before its lane builds (kernel_mistakes_check.cmake):
# each build stops in glslang or the -fsyntax-only check, so the test takes seconds.
add_test(NAME Kernels.MistakesFailEarly COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
         -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/kernel_mistakes -DGENERATOR=${CMAKE_GENERATOR}
         -DCXX=${CMAKE_CXX_COMPILER} -P ${CMAKE_CURRENT_SOURCE_DIR}/kernel_mistakes_check.cmake)
set_tests_properties(Kernels.MistakesFailEarly PROPERTIES TIMEOUT 300)
