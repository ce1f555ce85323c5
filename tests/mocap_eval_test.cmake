# mocap-eval end to end: runs mocap_eval_test.sh against the built tool (exit codes, JSON keys,
# chart, one-line errors naming the file).
set(tool ${BINARY_DIR}/bin/mocap-eval)
if(NOT EXISTS ${tool})
  message(FATAL_ERROR "mocap-eval is not built (${tool})")
endif()
execute_process(COMMAND sh ${SOURCE_DIR}/tests/mocap_eval_test.sh ${tool}
                        ${BINARY_DIR}/tests/mocap_eval_test
                RESULT_VARIABLE result OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT result EQUAL 0)
  message(FATAL_ERROR "mocap_eval_test.sh failed:\n${out}\n${err}")
endif()
message(STATUS "${out}")
