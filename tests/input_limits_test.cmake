# Issue 15, the tools' side of docs/fuzzing.md: a motion that claims more than its file holds, a
# clip retargeted only as far as the output needs, thread counts, range messages and --map.
set(SYNTH ${BINARY_DIR}/bin/mocap-synth)
set(SCAN ${BINARY_DIR}/bin/mocap-scan)
set(TMP ${BINARY_DIR}/tests/input_limits_test)
foreach(tool ${SYNTH} ${SCAN})
  if(NOT EXISTS ${tool})
    message(FATAL_ERROR "${tool} is not built")
  endif()
endforeach()
file(REMOVE_RECURSE ${TMP})
file(MAKE_DIRECTORY ${TMP})
include(${SOURCE_DIR}/tests/e2e_expect.cmake)

# Runs a tool expecting exit CODE and leaves its stderr in `err` (for the checks expect_exit
# does not make).
function(run_tool code tool)
  execute_process(COMMAND ${tool} ${ARGN} RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE e)
  if(NOT rc EQUAL ${code})
    message(FATAL_ERROR "${tool} ${ARGN}: exit ${rc}, expected ${code}\n${e}")
  endif()
  set(err "${e}" PARENT_SCOPE)
endfunction()
function(expect_in text words)
  string(FIND "${text}" "${words}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "expected '${words}' in:\n${text}")
  endif()
endfunction()

# A small rig keeps the renders cheap.
file(WRITE ${TMP}/rig.yaml "fps: 30\ncameras:\n  - name: cam0\n    depth: {width: 32, height: 24, fx: 29, fy: 29, cx: 15.5, cy: 11.5}\n    world_from_camera: [1, 0, 0, 0, 0, -1, 0, 1, 0, 0, -1, 3, 0, 0, 0, 1]\n")
# Three frames of our own skeleton (fuzz_make_seeds wrote it with WriteMotionBvh).
file(READ ${SOURCE_DIR}/tests/corpus/bvh/wave_3_frames.bvh bvh)
string(FIND "${bvh}" "MOTION" motion_at)
string(SUBSTRING "${bvh}" 0 ${motion_at} hierarchy)

# Item 5: joints with CHANNELS 0 and Frames: 100000000 (1.8 KB here too) aborted with
# std::bad_alloc; the BVH reader refuses a frame count that nothing in the file backs.
string(REGEX REPLACE "CHANNELS [0-9][A-Za-z ]*" "CHANNELS 0" nothing "${hierarchy}")
file(WRITE ${TMP}/nothing.bvh "${nothing}MOTION\nFrames: 100000000\nFrame Time: 0.0333333\n")
expect_exit(${SYNTH} mocap-synth 1 --motion ${TMP}/nothing.bvh --out ${TMP}/seq --frames 15
            --rig ${TMP}/rig.yaml)
run_tool(1 ${SYNTH} --motion ${TMP}/nothing.bvh --out ${TMP}/seq --rig ${TMP}/rig.yaml)
expect_in("${err}" "${TMP}/nothing.bvh:")
expect_in("${err}" "100000000 frames declared, but the hierarchy has no channels")

# Item 5: every source frame was retargeted even with --frames 15. Frames 10^5 s apart would be
# 6 million frames at 30 fps: an error for the whole clip, and fine for the two frames asked for.
string(REGEX REPLACE "Frame Time: [0-9.e-]+" "Frame Time: 100000" slow "${bvh}")
file(WRITE ${TMP}/slow.bvh "${slow}")
run_tool(1 ${SYNTH} --motion ${TMP}/slow.bvh --out ${TMP}/seq --rig ${TMP}/rig.yaml)
expect_in("${err}" "would be more than 1000000 frames")
expect_exit(${SYNTH} mocap-synth 0 --motion ${TMP}/slow.bvh --out ${TMP}/seq --frames 2
            --noise none --rig ${TMP}/rig.yaml --map mocap)
file(STRINGS ${TMP}/seq/cam0/frames.csv rows)
list(LENGTH rows count)
if(NOT count EQUAL 3)
  message(FATAL_ERROR "expected a header and 2 frames in cam0/frames.csv, found ${count} lines")
endif()

# Item 10: the advice to give a map comes with an option to give one.
run_tool(1 ${SYNTH} --motion ${TMP}/slow.bvh --out ${TMP}/seq --frames 2 --map ${TMP}/no_map.yaml)
expect_in("${err}" "${TMP}/no_map.yaml")

# Item 6: --threads 100000 crashed mocap-synth and mocap-scan; now bad usage naming the range.
run_tool(2 ${SYNTH} --motion builtin:wave --out ${TMP}/seq --threads 100000)
expect_in("${err}" "--threads")
expect_in("${err}" "0 to 256")
run_tool(2 ${SCAN} ${TMP}/seq --out ${TMP}/body --threads 100000)
expect_in("${err}" "0 to 256")

# Item 10: "--frames -3" printed the largest double in full (a 300-digit range bound).
foreach(option --frames --start)
  run_tool(2 ${SYNTH} --motion builtin:wave --out ${TMP}/seq ${option} -3)
  expect_in("${err}" "0 to 2147483647")
  string(REGEX MATCHALL "[0-9]+" numbers "${err}")
  foreach(number ${numbers})
    string(LENGTH "${number}" digits)
    if(digits GREATER 10)
      message(FATAL_ERROR "${option} -3: a ${digits}-digit number in:\n${err}")
    endif()
  endforeach()
endforeach()
