# The Install.* tests: what a library user does, end to end, in three steps (-DSTEP=...), each a test:
#   install   Install.Prefix: installs the build tree BUILD_DIR into a fresh prefix WORK_DIR/prefix and checks
#             that the installed CLI runs; the other two build against that prefix with find_package(popengine).
#   example   Install.ExampleBuildsAndRuns: builds examples/custom_problem (under SOURCE_DIR) and runs it on each
#             backend in BACKENDS; the example fails unless its GA finds its problem's optimum.
#   consumer  Install.ConsumerNamesDoNotCollide: builds and runs tests/install_consumer, a program whose own
#             headers share the names of popengine's.
# Usage:
#   cmake -DSTEP=... -DBUILD_DIR=... -DSOURCE_DIR=... -DWORK_DIR=... [-DBACKENDS=cpu,vulkan] -P install_check.cmake
foreach(variable STEP BUILD_DIR SOURCE_DIR WORK_DIR)
  if(NOT ${variable})
    message(FATAL_ERROR "install_check.cmake: -D${variable}=... is required")
  endif()
endforeach()

function(run_step what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE status)
  if(NOT status EQUAL 0)
    message(FATAL_ERROR "install check: ${what} failed (${status}): ${ARGN}")
  endif()
endfunction()

# Configures and builds the project in `source` against the prefix into WORK_DIR/<name>.
function(build_against_prefix name source)
  file(REMOVE_RECURSE ${WORK_DIR}/${name})
  run_step("configuring ${name}" ${CMAKE_COMMAND} -S ${source} -B ${WORK_DIR}/${name}
           -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix)
  run_step("building ${name}" ${CMAKE_COMMAND} --build ${WORK_DIR}/${name} -j2)
endfunction()

if(STEP STREQUAL "install")
  file(REMOVE_RECURSE ${WORK_DIR})
  run_step("install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK_DIR}/prefix)
  run_step("the installed CLI" ${WORK_DIR}/prefix/bin/popengine --help)
elseif(STEP STREQUAL "example")
  if(NOT BACKENDS)
    message(FATAL_ERROR "install_check.cmake: STEP example needs -DBACKENDS=...")
  endif()
  build_against_prefix(custom_problem ${SOURCE_DIR}/examples/custom_problem)
  string(REPLACE "," ";" backends "${BACKENDS}")
  foreach(backend ${backends})
    run_step("the example on ${backend}" ${WORK_DIR}/custom_problem/custom_problem ${backend})
  endforeach()
elseif(STEP STREQUAL "consumer")
  build_against_prefix(install_consumer ${SOURCE_DIR}/tests/install_consumer)
  run_step("the consumer" ${WORK_DIR}/install_consumer/install_consumer)
else()
  message(FATAL_ERROR "install_check.cmake: no STEP '${STEP}' (install, example or consumer)")
endif()
