# Every tool's --version (exit 0, one line "TOOL VERSION (libmocap VERSION, ...)" on stdout) and
# --help (exit 0, listing --version and --help; the defaults of options that have one).
set(TOOLS mocap-body mocap-calibrate mocap-convert mocap-eval mocap-export mocap-scan mocap-synth
    mocap-track mocap-train-detector mocap-view)
foreach(name ${TOOLS})
  set(tool ${BINARY_DIR}/bin/${name})
  if(NOT EXISTS ${tool})
    message(FATAL_ERROR "${tool} is not built")
  endif()
  execute_process(COMMAND ${tool} --version RESULT_VARIABLE rc OUTPUT_VARIABLE out
                  ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT err STREQUAL "")
    message(FATAL_ERROR "${name} --version: exit ${rc}, expected 0 and nothing on stderr\n${err}")
  endif()
  if(NOT out MATCHES "^${name} [0-9]+\\.[0-9]+\\.[0-9]+ \\(libmocap [0-9.]+, [^\n]+\\)\n$")
    message(FATAL_ERROR "${name} --version: expected '${name} X.Y.Z (libmocap X.Y.Z, ...)', "
                        "got:\n${out}")
  endif()
  execute_process(COMMAND ${tool} --help RESULT_VARIABLE rc OUTPUT_VARIABLE out)
  if(NOT rc EQUAL 0 OR NOT out MATCHES "--version" OR NOT out MATCHES "--help")
    message(FATAL_ERROR "${name} --help: exit ${rc}, expected 0 and --version listed\n${out}")
  endif()
  message(STATUS "${name}: ok")
endforeach()

# Defaults in --help, also of the tools that add options before ShowDefaultsInHelp or without it.
function(expect_help_default name pattern)
  execute_process(COMMAND ${BINARY_DIR}/bin/${name} --help OUTPUT_VARIABLE out)
  if(NOT out MATCHES "${pattern}")
    message(FATAL_ERROR "${name} --help: no default matching '${pattern}':\n${out}")
  endif()
endfunction()
expect_help_default(mocap-track "--temporal[^\n]*quadratic")
expect_help_default(mocap-calibrate "--refine-passes[^\n]*2")
expect_help_default(mocap-scan "--turn-step[^\n]*[0-9]")
expect_help_default(mocap-synth "--noise[^\n]*kinect-v1")
