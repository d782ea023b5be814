# popengine_add_problem(<target> NAME <id> KERNEL <header>)
#
# Compiles a GA problem's cost kernel (a header in the kernels/ subset of GLSL and C++, with the functions
# kernels/ga_ops.h names: ProblemCost, problem_start, problem_gene, problem_finish) into <target>, for both
# backends from the one source: shaders/cost.comp, ga_init.comp and ga_breed.comp compiled to SPIR-V with the
# problem and embedded, and the CPU backend's lane kernels (cpu_ga_lanes.cpp) compiled once per instruction set.
# <target> gets the include folder of a generated header popengine_problems/<id>.hpp that declares
#     const pe::ProblemKernels& pe::problems::<id>();
# which a pe::ga::Problem (ga/problem.hpp) names as its kernels. docs/kernels.md says what a kernel may use.
#
# The kernel's mistakes come first: glslang and a C++ check of the kernel alone (backends/kernel_check.cpp, with
# -fsyntax-only: well under a second) run before the lane builds, which take seconds each and would otherwise
# report a mistake three times, in the GCC vector types' words.
#
# POPENGINE_HOST_LANES_ONLY (ON/OFF): build only the lane build this machine's CPU runs, not all three, while
# developing a kernel. The program then runs only on CPUs with that instruction set.
#
# Reads: POPENGINE_KERNEL_DIR (kernels/), POPENGINE_SHADER_DIR (shaders/), POPENGINE_LANES_SOURCE
# (host/backends/cpu_ga_lanes.cpp), POPENGINE_LANES_INCLUDE_DIR (host/ or its installed copy, which holds
# backends/cpu_ga_lanes.hpp and problem_kernels.hpp), POPENGINE_KERNEL_CXX_FLAGS (the flags the kernels need to
# agree with the shaders bit for bit) and GLSLANG_VALIDATOR: popengine's own CMakeLists.txt sets them, as the
# installed popengineConfig.cmake does.

# The lane builds: namespace, the name device_description() shows, compiler flags. The -mno- flags undo
# -march=native, so that each build holds only its own instructions; host/backends/cpu_ga_dispatch.cpp picks
# one at run time.
set(POPENGINE_LANE_ISAS
    "avx512|AVX-512|-mavx512f -mavx512bw -mavx512dq -mavx512vl -Wno-psabi"
    "avx2|AVX2|-mavx2 -mno-avx512f -Wno-psabi"
    "generic|x86-64|-mno-avx2 -mno-avx -mno-avx512f -Wno-psabi")
option(POPENGINE_HOST_LANES_ONLY "Build only the CPU lane build this machine runs (faster kernel development)" OFF)
set(POPENGINE_GLSLANG_SCRIPT ${CMAKE_CURRENT_LIST_DIR}/popengine_glslang.cmake)

# The lane builds to compile: all three, or with POPENGINE_HOST_LANES_ONLY the one host/backends/cpu_ga_dispatch.cpp
# would pick here, known from what -march=native predefines.
function(popengine_lane_isas out)
  if(NOT POPENGINE_HOST_LANES_ONLY)
    set(${out} ${POPENGINE_LANE_ISAS} PARENT_SCOPE)
    return()
  endif()
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -march=native -dM -E -x c++ /dev/null
                  OUTPUT_VARIABLE macros RESULT_VARIABLE status)
  if(NOT status EQUAL 0)
    message(FATAL_ERROR "POPENGINE_HOST_LANES_ONLY: ${CMAKE_CXX_COMPILER} -march=native failed")
  endif()
  set(index 2)
  if(macros MATCHES "__AVX512F__" AND macros MATCHES "__AVX512BW__" AND macros MATCHES "__AVX512DQ__"
     AND macros MATCHES "__AVX512VL__")
    set(index 0)
  elseif(macros MATCHES "__AVX2__")
    set(index 1)
  endif()
  list(GET POPENGINE_LANE_ISAS ${index} isa)
  set(${out} "${isa}" PARENT_SCOPE)
endfunction()

# The library's own problems: a consumer's of the same name would replace them in its program (its definition of
# pe::problems::<id>() is found before the library's).
set(POPENGINE_BUILTIN_PROBLEMS walk sphere rastrigin rosenbrock ackley)

# Refuses, naming the problem, what popengine_add_problem could not build or would build wrong.
function(popengine_check_problem target name kernel_path)
  if(NOT name MATCHES "^[a-z_][a-z0-9_]*$")
    message(FATAL_ERROR "popengine_add_problem: NAME '${name}' must be a lower-case C identifier")
  endif()
  # The name becomes a C++ namespace and function: no keyword of the lower-case kind a problem might be called.
  set(keywords and auto bool break case catch char class const continue default delete do double else enum
      explicit export extern false float for friend goto if inline int long mutable namespace new not operator or
      private protected public register return short signed sizeof static struct switch template this throw true
      try typedef typeid typename union unsigned using virtual void volatile while xor)
  if(name IN_LIST keywords)
    message(FATAL_ERROR "popengine_add_problem: NAME '${name}' is a C++ keyword")
  endif()
  if(name IN_LIST POPENGINE_BUILTIN_PROBLEMS AND NOT POPENGINE_BUILDING_LIBRARY)
    message(FATAL_ERROR "popengine_add_problem: NAME '${name}' is a built-in problem's (${POPENGINE_BUILTIN_PROBLEMS})")
  endif()
  if(NOT TARGET ${target})
    message(FATAL_ERROR "popengine_add_problem(${name}): no target '${target}'")
  endif()
  # The SPIR-V headers are custom-command outputs, which only targets of the same folder can use.
  get_target_property(target_folder ${target} SOURCE_DIR)
  if(NOT target_folder STREQUAL CMAKE_CURRENT_SOURCE_DIR)
    message(FATAL_ERROR "popengine_add_problem(${name}): call it in the CMakeLists.txt that creates '${target}' "
                        "(${target_folder})")
  endif()
  if(NOT kernel_path)
    message(FATAL_ERROR "popengine_add_problem(${name}): KERNEL <header> is required")
  endif()
  get_filename_component(kernel ${kernel_path} ABSOLUTE)
  if(NOT EXISTS ${kernel})
    message(FATAL_ERROR "popengine_add_problem(${name}): no kernel header ${kernel}")
  endif()
  foreach(variable POPENGINE_KERNEL_DIR POPENGINE_SHADER_DIR POPENGINE_LANES_SOURCE POPENGINE_LANES_INCLUDE_DIR
                   GLSLANG_VALIDATOR)
    if(NOT ${variable})
      message(FATAL_ERROR "popengine_add_problem: ${variable} is not set (include popengine's package first)")
    endif()
  endforeach()
endfunction()

# The GLSL and the C++ check of problem `id`'s kernel, as the target popengine_problem_<id>_checks, which the lane
# builds wait for; sets `spirv_headers` to the SPIR-V headers.
function(popengine_problem_checks target id dir kernel)
  set(spirv_headers)
  foreach(shader cost ga_init ga_breed)
    set(header ${dir}/${shader}.spv.h)
    add_custom_command(
      OUTPUT ${header}
      COMMAND ${CMAKE_COMMAND} -DGLSLANG=${GLSLANG_VALIDATOR} -DPROBLEM=${id}
              "-DINCLUDES=${dir}/kernel|${POPENGINE_KERNEL_DIR}" -DSHADER=${POPENGINE_SHADER_DIR}/${shader}.comp
              -DHEADER=${header} -DNAME=spirv_${shader} -P ${POPENGINE_GLSLANG_SCRIPT}
      DEPENDS ${POPENGINE_SHADER_DIR}/${shader}.comp ${kernel} ${POPENGINE_GLSLANG_SCRIPT}
      DEPFILE ${header}.d
      COMMENT "glslang: ${shader}.comp with problem ${id} -> SPIR-V"
      VERBATIM)
    list(APPEND spirv_headers ${header})
  endforeach()
  get_filename_component(backends_dir ${POPENGINE_LANES_SOURCE} DIRECTORY)
  set(checked ${dir}/kernel_checked.stamp)
  add_custom_command(
    OUTPUT ${checked}
    COMMAND ${CMAKE_CXX_COMPILER} -std=c++20 -fsyntax-only ${POPENGINE_KERNEL_CXX_FLAGS} -Wno-unused-parameter
            -I${dir}/kernel -I${POPENGINE_KERNEL_DIR} -MD -MF ${checked}.d -MT ${checked}
            ${backends_dir}/kernel_check.cpp
    COMMAND ${CMAKE_COMMAND} -E touch ${checked}
    DEPENDS ${backends_dir}/kernel_check.cpp ${kernel}
    DEPFILE ${checked}.d
    COMMENT "Checking problem ${id}'s kernel (docs/kernels.md)"
    VERBATIM)
  add_custom_target(popengine_problem_${id}_checks DEPENDS ${spirv_headers} ${checked})
  add_dependencies(${target} popengine_problem_${id}_checks)
  set(spirv_headers ${spirv_headers} PARENT_SCOPE)
endfunction()

# The lane builds of problem `id`, compiled into `target` once the checks pass; sets `lane_namespaces` to the
# instruction sets built.
function(popengine_problem_lanes target id dir)
  popengine_lane_isas(isas)
  set(lane_namespaces)
  foreach(isa ${isas})
    string(REPLACE "|" ";" isa "${isa}")
    list(GET isa 0 isa_namespace)
    list(GET isa 1 isa_name)
    list(GET isa 2 isa_flags)
    separate_arguments(isa_flags)
    list(APPEND lane_namespaces ${isa_namespace})
    set(lanes popengine_problem_${id}_${isa_namespace})
    add_library(${lanes} OBJECT ${POPENGINE_LANES_SOURCE})
    add_dependencies(${lanes} popengine_problem_${id}_checks)
    # Exactly these, not the include_directories() of the caller's folder: a consumer's own common.h or
    # backends/cpu_ga_lanes.hpp must not stand in for the kernels' or the lane source's.
    set_property(TARGET ${lanes} PROPERTY INCLUDE_DIRECTORIES ${dir}/kernel ${POPENGINE_KERNEL_DIR}
                                                             ${POPENGINE_LANES_INCLUDE_DIR})
    # A problem's kernel need not use every argument of problem_gene. A build without a build type would compile
    # the 16-lane kernels unoptimised, many times slower: -O2 then.
    target_compile_options(${lanes} PRIVATE ${POPENGINE_KERNEL_CXX_FLAGS} ${isa_flags} -Wno-unused-parameter
                                            $<$<CONFIG:>:-O2>)
    target_compile_definitions(${lanes} PRIVATE POPENGINE_PROBLEM=${id} POPENGINE_LANE_ISA=${isa_namespace}
                               POPENGINE_LANE_ISA_NAME="${isa_name}")
    set_target_properties(${lanes} PROPERTIES CXX_STANDARD 20 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF
                                              POSITION_INDEPENDENT_CODE ON)
    target_sources(${target} PRIVATE $<TARGET_OBJECTS:${lanes}>)
  endforeach()
  set(lane_namespaces ${lane_namespaces} PARENT_SCOPE)
endfunction()

# ProblemKernels::lanes in the order of POPENGINE_LANE_ISAS, null for a build not made: sets `lane_declarations`,
# `lane_entries` and `data_length` for the generated source.
function(popengine_problem_entries id lane_namespaces)
  set(lane_declarations)
  set(lane_entries)
  set(data_length)
  foreach(isa ${POPENGINE_LANE_ISAS})
    string(REGEX REPLACE "\\|.*" "" isa_namespace "${isa}")
    if(isa_namespace IN_LIST lane_namespaces)
      string(APPEND lane_declarations "namespace ${isa_namespace} {\nextern const LaneKernels kernels;\n"
                                      "std::uint32_t data_length(std::uint32_t genes, std::uint32_t transforms);\n}\n")
      if(NOT data_length)
        set(data_length "&cpu_lanes::${id}::${isa_namespace}::data_length")
      endif()
      list(APPEND lane_entries "&cpu_lanes::${id}::${isa_namespace}::kernels")
    else()
      list(APPEND lane_entries "nullptr")
    endif()
  endforeach()
  list(JOIN lane_entries ", " lane_entries)
  set(lane_declarations "${lane_declarations}" PARENT_SCOPE)
  set(lane_entries "${lane_entries}" PARENT_SCOPE)
  set(data_length "${data_length}" PARENT_SCOPE)
endfunction()

function(popengine_add_problem target)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "NAME;KERNEL" "")
  popengine_check_problem("${target}" "${arg_NAME}" "${arg_KERNEL}")
  get_filename_component(kernel ${arg_KERNEL} ABSOLUTE)
  set(id ${arg_NAME})
  set(dir ${CMAKE_CURRENT_BINARY_DIR}/popengine_problem_${id})

  # kernels/ga_ops.h includes "popengine_problem.h": this problem's is the one on its include path. The path
  # inside is relative: glslang resolves includes from the including file's folder and takes no absolute path.
  file(RELATIVE_PATH kernel_from_wrapper ${dir}/kernel ${kernel})
  file(CONFIGURE OUTPUT ${dir}/kernel/popengine_problem.h CONTENT "#include \"${kernel_from_wrapper}\"\n")

  popengine_problem_checks(${target} ${id} ${dir} ${kernel})
  popengine_problem_lanes(${target} ${id} ${dir})
  popengine_problem_entries(${id} "${lane_namespaces}")

  # The problem's kernels as one object: its SPIR-V and its lane builds.
  set(source ${dir}/problem_${id}.cpp)
  file(CONFIGURE OUTPUT ${dir}/include/popengine_problems/${id}.hpp CONTENT
"// Generated by popengine_add_problem(${id}) from ${kernel}.
#pragma once
#include \"${POPENGINE_LANES_INCLUDE_DIR}/problem_kernels.hpp\"
namespace pe::problems {
const ProblemKernels& ${id}();
}
")
  file(CONFIGURE OUTPUT ${source} CONTENT
"// Generated by popengine_add_problem(${id}) from ${kernel}.
#include <cstdint>
#include \"${POPENGINE_LANES_INCLUDE_DIR}/backends/cpu_ga_lanes.hpp\"
#include \"include/popengine_problems/${id}.hpp\"
namespace pe::cpu_lanes::${id} {
${lane_declarations}}
namespace pe::problems {
namespace {
#include \"cost.spv.h\"
#include \"ga_init.spv.h\"
#include \"ga_breed.spv.h\"
}
const ProblemKernels& ${id}() {
    static const ProblemKernels kernels{\"${id}\", spirv_cost, spirv_ga_init, spirv_ga_breed,
                                        {${lane_entries}}, ${data_length}};
    return kernels;
}
}  // namespace pe::problems
")
  # Every include of the generated files names its file by absolute path or from beside it (the SPIR-V headers,
  # include/): the quoted includes find those first, so no header of <target>'s include path stands in for them.
  set_source_files_properties(${source} PROPERTIES OBJECT_DEPENDS "${spirv_headers}")
  target_sources(${target} PRIVATE ${source} ${spirv_headers})
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${dir}/include>)
endfunction()
