# homodiff C99 core: a static and a shared library with no dependency but
# libm. Installs headers, both libraries, an exported CMake package
# (find_package(homodiff)) and homodiff.pc (pkg-config).
cmake_minimum_required(VERSION 3.15)
# The version is defined once, in the public header.
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/include/homodiff/homodiff.h" _hd_version_lines
     REGEX "^#define HOMODIFF_VERSION_(MAJOR|MINOR|PATCH) +[0-9]+")
foreach(_part MAJOR MINOR PATCH)
  string(REGEX MATCH "HOMODIFF_VERSION_${_part} +([0-9]+)" _m "${_hd_version_lines}")
  if(NOT _m)
    message(FATAL_ERROR "HOMODIFF_VERSION_${_part} not found in include/homodiff/homodiff.h")
  endif()
  set(_hd_${_part} "${CMAKE_MATCH_1}")
endforeach()
project(homodiff_core VERSION ${_hd_MAJOR}.${_hd_MINOR}.${_hd_PATCH} LANGUAGES C)

# A consumer gets a Release build unless it asks otherwise.
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR AND NOT CMAKE_BUILD_TYPE
   AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# -Werror is for the project's own CI (core/run-tests.sh turns it on), not
# for a consumer's compiler.
option(HOMODIFF_WERROR "Treat compiler warnings as errors" OFF)
option(HOMODIFF_INSTALL "Generate the install rules" ON)
option(HOMODIFF_SHARED "Also build the shared library" ON)
# Tests are built by default only when core/ is the top-level project (not
# when the Python binding pulls the library in with add_subdirectory).
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  set(HOMODIFF_TOP_LEVEL ON)
else()
  set(HOMODIFF_TOP_LEVEL OFF)
endif()
option(HOMODIFF_BUILD_TESTS "Build the C tests (ctest)" ${HOMODIFF_TOP_LEVEL})
option(HOMODIFF_FUZZ "Build the libFuzzer target (clang only)" OFF)
# Per-method images (src/hd_select.h, docs/embedded.md): the methods and the
# family's schemes compiled in, by name; the others are refused by init
# (HD_ERR_METHOD / HD_ERR_SCHEME) and take no code. Default: all.
set(HOMODIFF_METHODS "all" CACHE STRING
    "Seeds' methods built in: all, or a list of bd;e2d;implicit;sides;sidl;sidp;sidmp;sihd1;sihd2")
set(HOMODIFF_SCHEMES "all" CACHE STRING
    "Family schemes built in: all, or a list of euler;taylor;implicit;sihd;filtering;equivalent")
function(homodiff_mask var names all)
  if(names STREQUAL "all")
    list(LENGTH all n)
    math(EXPR mask "(1 << ${n}) - 1")
  else()
    set(mask 0)
    foreach(name IN LISTS names)
      list(FIND all "${name}" i)
      if(i LESS 0)
        message(FATAL_ERROR "homodiff: unknown name '${name}' in ${var} (allowed: ${all})")
      endif()
      math(EXPR mask "${mask} | (1 << ${i})")
    endforeach()
  endif()
  set(${var}_MASK ${mask} PARENT_SCOPE)
endfunction()
homodiff_mask(HOMODIFF_METHODS "${HOMODIFF_METHODS}"
              "bd;e2d;implicit;sides;sidl;sidp;sidmp;sihd1;sihd2")
homodiff_mask(HOMODIFF_SCHEMES "${HOMODIFF_SCHEMES}"
              "euler;taylor;implicit;sihd;filtering;equivalent")

set(HOMODIFF_WARNINGS -Wall -Wextra -Wpedantic)
if(HOMODIFF_WERROR)
  list(APPEND HOMODIFF_WARNINGS -Werror)
endif()

set(HOMODIFF_SOURCES
  src/common.c
  src/diff.c
  src/cascade.c
  src/group.c
  src/family_common.c
  src/family.c
  src/linear.c
  src/offline.c)

# libm, declared as a dependency (also when cross-compiling, where
# find_library may not see the target's libm): every C compiler but MSVC's
# has it as -lm.
if(MSVC)
  set(HOMODIFF_LIBM "")
else()
  set(HOMODIFF_LIBM m)
endif()

function(homodiff_library name kind)
  add_library(${name} ${kind} ${HOMODIFF_SOURCES})
  target_include_directories(${name}
    PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  set_target_properties(${name} PROPERTIES
    C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF
    POSITION_INDEPENDENT_CODE ON OUTPUT_NAME homodiff
    VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
  if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${name} PRIVATE ${HOMODIFF_WARNINGS})
  endif()
  target_link_libraries(${name} PUBLIC ${HOMODIFF_LIBM})
  target_compile_definitions(${name} PRIVATE HD_METHODS=${HOMODIFF_METHODS_MASK}u
                                             HD_SCHEMES=${HOMODIFF_SCHEMES_MASK}u)
endfunction()

include(GNUInstallDirs)
# The static library (what the tests and the Python extension link) and the
# shared one, both named homodiff (libhomodiff.a, libhomodiff.so).
homodiff_library(homodiff_core STATIC)
add_library(homodiff::core ALIAS homodiff_core)
set_target_properties(homodiff_core PROPERTIES EXPORT_NAME static)
if(HOMODIFF_SHARED AND NOT CMAKE_SYSTEM_NAME STREQUAL "Generic") # bare metal: no shared libraries
  homodiff_library(homodiff_shared SHARED)
  add_library(homodiff::shared ALIAS homodiff_shared)
  set_target_properties(homodiff_shared PROPERTIES EXPORT_NAME shared)
  set(HOMODIFF_INSTALLED_TARGETS homodiff_core homodiff_shared)
else()
  set(HOMODIFF_INSTALLED_TARGETS homodiff_core)
endif()

if(HOMODIFF_INSTALL)
  include(CMakePackageConfigHelpers)
  set(HOMODIFF_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/homodiff)
  install(TARGETS ${HOMODIFF_INSTALLED_TARGETS} EXPORT homodiffTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(FILES include/homodiff/homodiff.h include/homodiff/homodiff_flavour.h
                include/homodiff/homodiff_family.h include/homodiff/linear.h
                include/homodiff/offline.h
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/homodiff)
  install(EXPORT homodiffTargets NAMESPACE homodiff:: DESTINATION ${HOMODIFF_CMAKEDIR})
  configure_package_config_file(cmake/homodiffConfig.cmake.in
    ${CMAKE_CURRENT_BINARY_DIR}/homodiffConfig.cmake INSTALL_DESTINATION ${HOMODIFF_CMAKEDIR})
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/homodiffConfigVersion.cmake
    VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/homodiffConfig.cmake
                ${CMAKE_CURRENT_BINARY_DIR}/homodiffConfigVersion.cmake
          DESTINATION ${HOMODIFF_CMAKEDIR})
  # relocatable: the prefix is found from the .pc file's own place, so that
  # cmake --install --prefix DIR gives a correct file
  file(RELATIVE_PATH HOMODIFF_PC_UP "/p/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/p")
  configure_file(cmake/homodiff.pc.in ${CMAKE_CURRENT_BINARY_DIR}/homodiff.pc @ONLY)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/homodiff.pc
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
endif()

if(HOMODIFF_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
