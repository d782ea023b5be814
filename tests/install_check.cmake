# Install.ExampleBuildsAndRuns: what a library user does, end to end. Installs the build tree BUILD_DIR into a
# fresh prefix under WORK_DIR, checks that the installed CLI runs, configures and builds examples/custom_problem
# (SOURCE_DIR) against the prefix with find_package(popengine), and runs it on each backend in BACKENDS; the
# example fails unless its GA finds its problem's optimum. Usage:
#   cmake -DBUILD_DIR=... -DSOURCE_DIR=... -DWORK_DIR=... -DBACKENDS=cpu,vulkan -P install_check.cmake
foreach(variable BUILD_DIR SOURCE_DIR WORK_DIR BACKENDS)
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

file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)
set(example ${WORK_DIR}/custom_problem)
run_step("install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
run_step("the installed CLI" ${prefix}/bin/popengine --help)
run_step("configuring the example" ${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/custom_problem -B ${example}
         -DCMAKE_PREFIX_PATH=${prefix})
run_step("building the example" ${CMAKE_COMMAND} --build ${example} -j2)
string(REPLACE "," ";" backends ${BACKENDS})
foreach(backend ${backends})
  run_step("the example on ${backend}" ${example}/custom_problem ${backend})
endforeach()
