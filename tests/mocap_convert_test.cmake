# mocap-convert's command line: exit codes (1 with one line naming the file on a missing or
# corrupt recording, 2 on bad usage). The conversion itself is tested in sensor/oni_test.
set(tool ${BINARY_DIR}/bin/mocap-convert)
if(NOT EXISTS ${tool})
  message(FATAL_ERROR "mocap-convert is not built (${tool})")
endif()
execute_process(COMMAND sh ${SOURCE_DIR}/tests/mocap_convert_test.sh ${tool}
                        ${BINARY_DIR}/tests/mocap_convert_test
                RESULT_VARIABLE result OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT result EQUAL 0)
  message(FATAL_ERROR "mocap_convert_test.sh failed:\n${out}\n${err}")
endif()
message(STATUS "${out}")
