# C benchmark of the homodiff core (issue 6). Built by `python -m bench` into
# a temporary build directory:
#   cmake -S bench/c -B BUILD -DCMAKE_BUILD_TYPE=Release && cmake --build BUILD
# The core is compiled from ../../core with the same flags (-O2 by default,
# see BENCH_OPT_FLAGS) so that the figures describe one build.
cmake_minimum_required(VERSION 3.15)
project(homodiff_bench C)

set(BENCH_OPT_FLAGS "-O2" CACHE STRING "Optimisation flags of the benchmark build (core + bench)")
# One set of flags for every target of this build, the core included.
set(CMAKE_C_FLAGS_RELEASE "${BENCH_OPT_FLAGS}" CACHE STRING "" FORCE)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

# The core's own tests and -Werror are not part of a benchmark build.
set(HOMODIFF_WERROR OFF CACHE BOOL "" FORCE)
set(HOMODIFF_BUILD_TESTS OFF CACHE BOOL "" FORCE)
set(BUILD_TESTING OFF CACHE BOOL "" FORCE)
add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../../core ${CMAKE_CURRENT_BINARY_DIR}/core EXCLUDE_FROM_ALL)

add_executable(bench_core bench_core.c)
set_target_properties(bench_core PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(bench_core PRIVATE -Wall -Wextra)
target_link_libraries(bench_core PRIVATE homodiff_core m)
string(TOUPPER "${CMAKE_BUILD_TYPE}" _bt)
target_compile_definitions(bench_core PRIVATE
  "BENCH_C_FLAGS=\"${CMAKE_C_FLAGS} ${CMAKE_C_FLAGS_${_bt}}\""
  "BENCH_C_COMPILER=\"${CMAKE_C_COMPILER_ID} ${CMAKE_C_COMPILER_VERSION}\"")
