# mocap-scan end to end (docs/shape.md): bad input exits 1 with one line and writes nothing, bad
# usage exits 2; a short synthetic scan-pose sequence (Kinect v1 noise, a subject of another
# build than the template) gives a body folder with a confidence per vertex, its still frames
# detected, that mocap-body info and mocap-track --body accept.
set(SCAN ${BINARY_DIR}/bin/mocap-scan)
set(SYNTH ${BINARY_DIR}/bin/mocap-synth)
set(BODY ${BINARY_DIR}/bin/mocap-body)
set(TRACK ${BINARY_DIR}/bin/mocap-track)
set(TMP ${BINARY_DIR}/tests/mocap_scan_test)
foreach(tool ${SCAN} ${SYNTH} ${BODY} ${TRACK})
  if(NOT EXISTS ${tool})
    message(FATAL_ERROR "${tool} is not built")
  endif()
endforeach()
file(REMOVE_RECURSE ${TMP})
file(MAKE_DIRECTORY ${TMP})

# The two-Kinect rig at half resolution (320 x 240), to keep the test short.
set(rig "fps: 30\ncameras:\n")
foreach(camera "cam0|0.7071067811865476, 0, -0.7071067811865475, 1.7677669529663687|-0.7071067811865475, 0, -0.7071067811865476, 1.7677669529663689"
               "cam1|0.7071067811865476, 0, 0.7071067811865475, -1.7677669529663687|0.7071067811865475, 0, -0.7071067811865476, 1.7677669529663689")
  string(REPLACE "|" ";" parts "${camera}")
  list(GET parts 0 name)
  list(GET parts 1 row0)
  list(GET parts 2 row2)
  string(APPEND rig "  - name: ${name}\n    depth: {width: 320, height: 240, fx: 290, fy: 290, cx: 159.5, cy: 119.5, distortion: [0, 0, 0, 0, 0], scale: 0.001}\n    color: {registered: true}\n    world_from_camera:\n      - [${row0}]\n      - [0, -1, 0, 1]\n      - [${row2}]\n      - [0, 0, 0, 1]\n")
endforeach()
file(WRITE ${TMP}/rig.yaml "${rig}")
# 2 s standing still in the A-pose, then the slow start of the turn (yaw 3.5 degrees at frame 80).
execute_process(COMMAND ${SYNTH} --motion builtin:scan-pose --out ${TMP}/seq --frames 90
                        --rig ${TMP}/rig.yaml --shape height=1.82,torso_girth=1.1
                        --noise kinect-v1 --seed 3
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "mocap-synth failed (${rc}):\n${err}")
endif()

include(${SOURCE_DIR}/tests/e2e_expect.cmake)
function(expect code)
  expect_exit(${SCAN} mocap-scan ${code} ${ARGN})
  set(output "${output}" PARENT_SCOPE)
  set(error_output "${error_output}" PARENT_SCOPE)
endfunction()

expect(1 ${TMP}/missing_seq --out ${TMP}/body)
expect(1 ${TMP}/seq --out ${TMP}/body --frames 500:600)
file(MAKE_DIRECTORY ${TMP}/not_a_body)
file(WRITE ${TMP}/not_a_body/notes.txt "keep me")
expect(1 ${TMP}/seq --out ${TMP}/not_a_body --frames 0:20 --shape-sweeps 0)
expect(2 ${TMP}/seq --out ${TMP}/body --frames 9:3)
expect(2 ${TMP}/seq --out ${TMP}/body --frames abc)
expect(2 ${TMP}/seq)
if(EXISTS ${TMP}/body OR NOT EXISTS ${TMP}/not_a_body/notes.txt)
  message(FATAL_ERROR "a failed run wrote ${TMP}/body or replaced ${TMP}/not_a_body")
endif()

# The shape search is left out (--shape-sweeps 0: the height from the cloud, then the
# deformation) to keep the test short; bench/scan_results.sh runs the whole method.
expect(0 ${TMP}/seq --out ${TMP}/body --shape-sweeps 0 --pose ${TMP}/pose.csv
       --joints ${TMP}/joints.csv)
if(NOT error_output MATCHES "mocap-scan: 6/6 steps, [0-9.]+ steps/s, took [0-9:]+\n")
  message(FATAL_ERROR "no final progress line 'mocap-scan: 6/6 steps ...' in:\n${error_output}")
endif()
foreach(f body/skeleton.yaml body/mesh.ply body/skinning.csv body/confidence.csv pose.csv
    joints.csv)
  if(NOT EXISTS ${TMP}/${f})
    message(FATAL_ERROR "missing ${TMP}/${f}")
  endif()
endforeach()
# The still frames: the first 2 s (60 frames) and a few of the slow start of the turn, not all 90.
if(NOT output MATCHES "frames: ([0-9]+) \\(0\\.\\.([0-9]+)\\), detected as still")
  message(FATAL_ERROR "no still-frame line in the report:\n${output}")
endif()
if(CMAKE_MATCH_2 LESS 58 OR CMAKE_MATCH_2 GREATER 80)
  message(FATAL_ERROR "still frames end at ${CMAKE_MATCH_2}, expected 58..80:\n${output}")
endif()
# The frames after the still ones (the turn starting) are registered and fill in the sides.
if(NOT output MATCHES "turning frames: ([0-9]+) of ([0-9]+) registered, ([0-9]+) points added")
  message(FATAL_ERROR "no turning-frame line in the report:\n${output}")
endif()
if(CMAKE_MATCH_1 LESS 1)
  message(FATAL_ERROR "no turning frame was registered:\n${output}")
endif()
if(NOT output MATCHES "height=1\\.8[0-4]")
  message(FATAL_ERROR "the fitted height is not 1.80..1.84 m:\n${output}")
endif()
message(STATUS "${output}")

execute_process(COMMAND ${BODY} info ${TMP}/body RESULT_VARIABLE rc OUTPUT_VARIABLE out
                ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "mocap-body info rejects the scanned body (${rc}):\n${out}${err}")
endif()
execute_process(COMMAND ${TRACK} ${TMP}/seq --out ${TMP}/result --body ${TMP}/body --init truth
                        --frames 0:3
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT EXISTS ${TMP}/result/joints.csv)
  message(FATAL_ERROR "mocap-track --body rejects the scanned body (${rc}):\n${out}${err}")
endif()
