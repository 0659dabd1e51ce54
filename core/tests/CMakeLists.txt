# C tests of the core (ctest). Each test is one module's file.
set(HOMODIFF_TESTS
  test_explicit
  test_implicit
  test_semi_implicit
  test_projector
  test_cascade
  test_errors
  test_properties
  test_vectors
  test_multi
  test_vpow
  test_family
  test_linear
  test_offline)
set(HOMODIFF_VECTORS "${CMAKE_CURRENT_SOURCE_DIR}/../../tests/vectors/reference.txt"
    CACHE FILEPATH "Reference vectors written by tests/vectors/generate.py")
foreach(t IN LISTS HOMODIFF_TESTS)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${t}.c")
    add_executable(${t} ${t}.c)
    target_link_libraries(${t} PRIVATE homodiff::core)
    target_include_directories(${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                                            ${CMAKE_CURRENT_SOURCE_DIR}/../src)
    set_target_properties(${t} PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
                                          C_EXTENSIONS OFF)
    if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
      target_compile_options(${t} PRIVATE ${HOMODIFF_WARNINGS})
    endif()
    add_test(NAME ${t} COMMAND ${t})
  endif()
endforeach()
set(HOMODIFF_FAMILY_VECTORS "${CMAKE_CURRENT_SOURCE_DIR}/../../tests/vectors/family.txt"
    CACHE FILEPATH "Family reference vectors written by tests/vectors/generate.py")
if(TARGET test_family)
  set_tests_properties(test_family PROPERTIES ENVIRONMENT
                       "HOMODIFF_FAMILY_VECTORS=${HOMODIFF_FAMILY_VECTORS}")
endif()
if(TARGET test_vectors)
  set_tests_properties(test_vectors PROPERTIES ENVIRONMENT "HOMODIFF_VECTORS=${HOMODIFF_VECTORS}")
endif()

if(HOMODIFF_FUZZ)
  add_executable(fuzz_core fuzz_core.c)
  target_link_libraries(fuzz_core PRIVATE homodiff::core)
  target_compile_options(fuzz_core PRIVATE -fsanitize=fuzzer,address,undefined ${HOMODIFF_WARNINGS})
  target_link_options(fuzz_core PRIVATE -fsanitize=fuzzer,address,undefined)
endif()

# Per-method builds (src/hd_select.h): the library compiled with only bd and
# sihd2 and the family's taylor must refuse the others and give the same bits
# for the ones it keeps (test_select.c, test_select.cmake).
set(HOMODIFF_SELECT_SOURCES ${HOMODIFF_SOURCES})
list(TRANSFORM HOMODIFF_SELECT_SOURCES PREPEND "${PROJECT_SOURCE_DIR}/")
add_library(homodiff_select STATIC ${HOMODIFF_SELECT_SOURCES})
target_include_directories(homodiff_select PUBLIC ${PROJECT_SOURCE_DIR}/include
                                           PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(homodiff_select PRIVATE HD_METHODS=0x101u HD_SCHEMES=0x2u)
set_target_properties(homodiff_select PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
                                                 C_EXTENSIONS OFF)
target_link_libraries(homodiff_select PUBLIC ${HOMODIFF_LIBM})
foreach(kind full selected)
  add_executable(test_select_${kind} test_select.c)
  set_target_properties(test_select_${kind} PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
                                                       C_EXTENSIONS OFF)
  if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(test_select_${kind} PRIVATE ${HOMODIFF_WARNINGS})
  endif()
endforeach()
target_link_libraries(test_select_full PRIVATE homodiff::core)
target_link_libraries(test_select_selected PRIVATE homodiff_select)
target_compile_definitions(test_select_selected PRIVATE HD_SELECTED=1)
# (a cross build runs both under its emulator: the driver gets it)
string(REPLACE ";" " " HOMODIFF_EMULATOR "${CMAKE_CROSSCOMPILING_EMULATOR}")
add_test(NAME test_select COMMAND ${CMAKE_COMMAND} -DFULL=$<TARGET_FILE:test_select_full>
         -DSELECTED=$<TARGET_FILE:test_select_selected> "-DEMULATOR=${HOMODIFF_EMULATOR}"
         -P ${CMAKE_CURRENT_SOURCE_DIR}/test_select.cmake)
