# Kernels.MistakesFailEarly: a kernel with each of a first problem's usual mistakes fails to build with a message
# that names the fix, before any lane build of cpu_ga_lanes.cpp has started, and the fix passes. The kernel is
# the custom_problem example's with one line replaced; the example's own kernel must pass the same checks. Usage:
#   cmake -DSOURCE_DIR=... -DWORK_DIR=... -DGENERATOR=... -DCXX=... -P kernel_mistakes_check.cmake
foreach(variable SOURCE_DIR WORK_DIR GENERATOR CXX)
  if(NOT ${variable})
    message(FATAL_ERROR "kernel_mistakes_check.cmake: -D${variable}=... is required")
  endif()
endforeach()

set(build ${WORK_DIR}/build)
set(kernel ${WORK_DIR}/kernel.h)
file(READ ${SOURCE_DIR}/examples/custom_problem/shifted_sphere.h example)
set(line "KERNEL_PRECISE lane_float sum = cost.sum + d * d;")

# Writes the example's kernel with `line` replaced by `replacement`, and the portable math included.
function(write_kernel replacement)
  string(REPLACE "${line}" "${replacement}" text "${example}")
  if(text STREQUAL example AND NOT replacement STREQUAL line)
    message(FATAL_ERROR "kernel mistakes: the example no longer holds '${line}'")
  endif()
  file(WRITE ${kernel} "#include \"problem_math.h\"\n${text}")
endfunction()

# Builds only the checks (glslang and kernel_check.cpp), which `what` must pass.
function(check_kernel what)
  execute_process(COMMAND ${CMAKE_COMMAND} --build ${build} --target popengine_problem_kernel_mistake_checks
                  RESULT_VARIABLE status OUTPUT_VARIABLE output ERROR_VARIABLE output)
  if(NOT status EQUAL 0)
    message(FATAL_ERROR "kernel mistakes: ${what} fails the checks:\n${output}")
  endif()
endfunction()

file(REMOVE_RECURSE ${WORK_DIR})
write_kernel("${line}")
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/kernel_mistakes -B ${build} -G ${GENERATOR}
                        -DCMAKE_CXX_COMPILER=${CXX} -DPOPENGINE_SOURCE_DIR=${SOURCE_DIR} -DKERNEL=${kernel}
                RESULT_VARIABLE status OUTPUT_VARIABLE output ERROR_VARIABLE output)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "kernel mistakes: configuring failed:\n${output}")
endif()
check_kernel("the example's own kernel")

# Each mistake, the words its failure must hold, and the fix those words name, which must pass the checks.
set(mistakes
    "lane_float half = gene - PROBLEM_DATA(i)\\; KERNEL_PRECISE lane_float sum = cost.sum + half * half\\;"
    "'half' is a GLSL keyword or reserved word.*rename it"
    "lane_float halfway = gene - PROBLEM_DATA(i)\\; KERNEL_PRECISE lane_float sum = cost.sum + halfway * halfway\\;"
    "KERNEL_PRECISE lane_float sum = cost.sum + cos(d)\\;"
    "cos is not portable: use kernels/problem_math.h.*portable_cos_turns"
    "KERNEL_PRECISE lane_float sum = cost.sum + portable_cos_turns(d / 6.28318531f)\\;"
    "lane_float sum = cost.sum\\; if (gene < 0.0f) sum = sum + d * d\\;"
    "a lane_mask is not a bool: choose per lane with lane_select"
    "lane_float sum = cost.sum + lane_select(gene < 0.0f, d * d, lanes_f(0.0f))\\;"
    "KERNEL_PRECISE lane_float sum = cost.sum + d * 0.1\\;"
    "write float literals, 0.1f"
    "KERNEL_PRECISE lane_float sum = cost.sum + d * 0.1f\\;")
list(LENGTH mistakes count)
math(EXPR last "${count} - 1")
foreach(i RANGE 0 ${last} 3)
  math(EXPR j "${i} + 1")
  math(EXPR k "${i} + 2")
  list(GET mistakes ${i} mistake)
  list(GET mistakes ${j} expected)
  list(GET mistakes ${k} fix)
  write_kernel("${mistake}")
  execute_process(COMMAND ${CMAKE_COMMAND} --build ${build} RESULT_VARIABLE status OUTPUT_VARIABLE output
                  ERROR_VARIABLE output)
  if(status EQUAL 0)
    message(FATAL_ERROR "kernel mistakes: '${mistake}' built")
  endif()
  if(NOT output MATCHES "${expected}")
    message(FATAL_ERROR "kernel mistakes: '${mistake}' failed without '${expected}':\n${output}")
  endif()
  file(GLOB_RECURSE lane_objects ${build}/*cpu_ga_lanes.cpp.o)
  if(output MATCHES "cpu_ga_lanes" OR lane_objects)
    message(FATAL_ERROR "kernel mistakes: '${mistake}' failed only after a lane build started:\n${output}")
  endif()
  write_kernel("${fix}")
  check_kernel("the fix '${fix}'")
  message(STATUS "'${mistake}': fails first, naming the fix")
endforeach()
