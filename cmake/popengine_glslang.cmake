# Compiles one of a problem's shaders to a SPIR-V header with glslangValidator and, where glslang fails on a name
# the C++ builds accept, says what to do: a GLSL keyword or reserved word (half, input, filter, sample, ...) used as
# a name compiles as C++, and only glslang refuses it. popengine_add_problem (popengine_problem.cmake) runs
#     cmake -DGLSLANG=<glslangValidator> -DPROBLEM=<id> -DINCLUDES=<dir>|<dir> -DSHADER=<x.comp> -DHEADER=<x.spv.h>
#           -DNAME=<array name> -P popengine_glslang.cmake
cmake_minimum_required(VERSION 3.25)
string(REPLACE "|" ";" includes "${INCLUDES}")
list(TRANSFORM includes PREPEND "-I")
execute_process(COMMAND ${GLSLANG} -V --target-env vulkan1.1 ${includes} --depfile ${HEADER}.d --vn ${NAME}
                        -o ${HEADER} ${SHADER}
                OUTPUT_VARIABLE output ERROR_VARIABLE output RESULT_VARIABLE status)
if(status EQUAL 0)
  return()
endif()
# GLSL 4.50's keywords that C++ takes as names, which glslang reports as the token it did not expect (its type
# names and precision qualifiers too, matched below); reserved words and gl_ names it reports by name.
set(keywords attribute atomic_uint buffer centroid coherent discard flat in inout invariant layout
    noperspective out patch precise precision readonly restrict sample shared smooth subroutine uniform
    varying writeonly)
string(STRIP "${output}" output)
message("${output}")
set(word)
if(output MATCHES "'([A-Za-z_0-9]+)' : Reserved word")
  set(word ${CMAKE_MATCH_1})
elseif(output MATCHES "'(gl_[A-Za-z_0-9]*)' : identifiers starting with")
  set(word ${CMAKE_MATCH_1})
elseif(output MATCHES "syntax error, unexpected ([A-Z_0-9]+)")
  string(TOLOWER ${CMAKE_MATCH_1} token)
  string(REGEX REPLACE "^(high|medium|low)_precision$" "\\1p" token ${token})
  if(token IN_LIST keywords OR token MATCHES "^(mediump|highp|lowp)$"
     OR token MATCHES "^[biud]?vec[234]$|^d?mat[234](x[234])?$|^[iu]?(sampler|image|texture)[0-9A-Za-z]+$")
    set(word ${token})
  endif()
endif()
# Unformatted, so that the hint reads as one line wherever the build prints it.
if(word)
  message("popengine_add_problem(${PROBLEM}): '${word}' is a GLSL keyword or reserved word, which a kernel cannot use "
          "as a name: rename it (docs/kernels.md lists the words to avoid)")
endif()
message(FATAL_ERROR "popengine_add_problem(${PROBLEM}): glslang failed (${status})")
