# Shared by the end-to-end tests of the tools (tests/*_test.cmake, run with cmake -P):
#   expect_exit(TOOL_PATH TOOL_NAME CODE args...)
# runs the tool with the arguments and fails the test unless it exits with CODE; a tool that
# exits 1 (bad input) must print exactly one line, starting "TOOL_NAME: ", on stderr (DESIGN.md
# §7; progress lines before it aside). The tool's standard output is left in `output`, its stderr in
# `error_output`, in the caller's scope.
function(expect_exit tool name code)
  execute_process(COMMAND ${tool} ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out
                  ERROR_VARIABLE err)
  if(NOT rc EQUAL ${code})
    message(FATAL_ERROR "${name} ${ARGN}: exit ${rc}, expected ${code}\n${out}${err}")
  endif()
  set(error_output "${err}" PARENT_SCOPE)
  if(code EQUAL 1)
    # Progress lines off a terminal ("TOOL: [stage: ]12/30 frames, 4.1 fps, ETA 0:04", "TOOL:
    # ... as it runs: PATH") may come before the error line: the one line is counted without them.
    # Each line between two newlines of its own, so that a pattern can take whole lines.
    string(REPLACE "\n" "\n\n" err "\n${err}\n")
    string(REGEX REPLACE
           "\n${name}: ([^\n:]*: )?[0-9]+(/[0-9]+)? [a-z]+(, [0-9.]+ [a-z/]+)?(, (ETA|took) [0-9:]+)?\n"
           "" err "${err}")
    string(REGEX REPLACE "\n${name}: [^\n]* as it runs: [^\n]*\n" "" err "${err}")
    string(REPLACE "\n\n" "\n" err "${err}")
    string(STRIP "${err}" err)
    string(FIND "${err}" "\n" newline)
    if(NOT newline EQUAL -1 OR NOT err MATCHES "^${name}: ")
      message(FATAL_ERROR "${name} ${ARGN}: expected one error line, got:\n${err}")
    endif()
    message(STATUS "exit 1: ${err}")
  endif()
  set(output "${out}" PARENT_SCOPE)
endfunction()
