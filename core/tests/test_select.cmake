# ctest driver of test_select.c: the full and the selected build must both
# pass their own checks and print the same bytes.
separate_arguments(emulator UNIX_COMMAND "${EMULATOR}")  # empty for a native build
foreach(exe FULL SELECTED)
  execute_process(COMMAND ${emulator} "${${exe}}" OUTPUT_VARIABLE out_${exe}
                  RESULT_VARIABLE rc_${exe})
  if(NOT rc_${exe} EQUAL 0)
    message(FATAL_ERROR "test_select: the ${exe} build failed its checks (${rc_${exe}})")
  endif()
endforeach()
string(LENGTH "${out_FULL}" len)
if(len LESS 1000)
  message(FATAL_ERROR "test_select: the full build printed too little (${len} bytes)")
endif()
if(NOT out_FULL STREQUAL out_SELECTED)
  message(FATAL_ERROR "test_select: the selected build computes other values than the full one")
endif()
