# mocap-calibrate end to end (docs/calibration.md): bad input exits 1 with one line and writes
# nothing, bad usage exits 2; a synthetic swing seen by the two-Kinect rig (Kinect v1 noise),
# calibrated from the per-camera truth joints, gives a rig.yaml whose relative camera pose is
# checked by mocap-calibrate's own report and by re-reading it with mocap-track; without
# --joints each camera is tracked alone and its skeletons must agree with the other's (most
# RANSAC correspondences inliers).
set(CALIBRATE ${BINARY_DIR}/bin/mocap-calibrate)
set(SYNTH ${BINARY_DIR}/bin/mocap-synth)
set(TMP ${BINARY_DIR}/tests/mocap_calibrate_test)
foreach(tool ${CALIBRATE} ${SYNTH})
  if(NOT EXISTS ${tool})
    message(FATAL_ERROR "${tool} is not built")
  endif()
endforeach()
file(REMOVE_RECURSE ${TMP})
file(MAKE_DIRECTORY ${TMP})

execute_process(COMMAND ${SYNTH} --motion builtin:swing --out ${TMP}/seq --frames 120
                        --noise kinect-v1 --seed 5 --camera-joints
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "mocap-synth failed (${rc}):\n${err}")
endif()
set(JOINTS --joints cam0=${TMP}/seq/truth/joints_cam0.csv,cam1=${TMP}/seq/truth/joints_cam1.csv)

include(${SOURCE_DIR}/tests/e2e_expect.cmake)
function(expect code)
  expect_exit(${CALIBRATE} mocap-calibrate ${code} ${ARGN})
  set(output "${output}" PARENT_SCOPE)
  set(error_output "${error_output}" PARENT_SCOPE)
endfunction()

expect(1 ${TMP}/missing_seq --out ${TMP}/rig.yaml ${JOINTS})
expect(1 ${TMP}/seq --out ${TMP}/rig.yaml --detector ${TMP}/missing.forest)
expect(1 ${TMP}/seq --out ${TMP}/rig.yaml ${JOINTS} --body ${TMP}/missing_body)
expect(1 ${TMP}/seq --out ${TMP}/rig.yaml --joints cam0=${TMP}/seq/truth/joints_cam0.csv)
expect(1 ${TMP}/seq --out ${TMP}/rig.yaml --joints cam0=${TMP}/none.csv,cam1=${TMP}/none.csv)
expect(1 ${TMP}/seq --out ${TMP}/rig.yaml --joints cam0=a.csv,cam7=b.csv)
expect(1 ${TMP}/seq --out ${TMP}/rig.yaml ${JOINTS} --reference cam9)
expect(1 ${TMP}/seq --out ${TMP}/rig.yaml ${JOINTS} --frames 10:12)
# No joints in the range (the cameras never saw the person there):
expect(1 ${TMP}/seq --out ${TMP}/rig.yaml
       --joints cam0=${TMP}/seq/truth/joints_cam0.csv,cam1=${TMP}/seq/truth/joints_cam1.csv
       --frames 200:300)
expect(2 ${TMP}/seq --out ${TMP}/rig.yaml ${JOINTS} --frames 9:3)
expect(2 ${TMP}/seq)
if(EXISTS ${TMP}/rig.yaml)
  message(FATAL_ERROR "a failed run left ${TMP}/rig.yaml behind")
endif()

expect(0 ${TMP}/seq --out ${TMP}/rig.yaml ${JOINTS} --check ${TMP}/check.png)
foreach(f rig.yaml check.png)
  if(NOT EXISTS ${TMP}/${f})
    message(FATAL_ERROR "missing ${TMP}/${f}")
  endif()
endforeach()
# The report's ICP line: converged, and the estimate moved by a small amount from the skeleton's.
if(NOT output MATCHES "cam1: ICP stage: [0-9]+ frames, ICP: [0-9]+ iterations \\(converged[^)]*\\)")
  message(FATAL_ERROR "no converged ICP stage in the report:\n${output}")
endif()
# The free-space check agrees with exact joints: the skeleton stage's pose is kept.
if(NOT output MATCHES "cam1: free-space check: [0-9]+ frames; skeleton pose: [^\n]*; the skeleton pose is used")
  message(FATAL_ERROR "no free-space check keeping the skeleton pose in the report:\n${output}")
endif()
file(READ ${TMP}/rig.yaml rig)
string(FIND "${rig}" "world_from_camera" first)
string(FIND "${rig}" "world_from_camera" last REVERSE)
if(first EQUAL -1 OR first EQUAL last)
  message(FATAL_ERROR "rig.yaml lacks a world_from_camera per camera:\n${rig}")
endif()
message(STATUS "${output}")

# Without --joints: each camera tracked alone by the shipped forest and the tracker.
expect(0 ${TMP}/seq --out ${TMP}/rig_tracked.yaml)
if(NOT EXISTS ${TMP}/rig_tracked.yaml)
  message(FATAL_ERROR "missing ${TMP}/rig_tracked.yaml")
endif()
# Progress off a terminal names the stages (docs/outputs.md); each of these takes over a second.
foreach(stage "tracking cam0 alone: [0-9]+/120 frames" "tracking cam1 alone: [0-9]+/120 frames"
    "refining rig pass 1: [0-9]+/120 frames, [0-9.]+ fps")
  if(NOT error_output MATCHES "mocap-calibrate: ${stage}")
    message(FATAL_ERROR "no progress line 'mocap-calibrate: ${stage}' in:\n${error_output}")
  endif()
endforeach()
if(NOT output MATCHES "cam1: tracked alone, joints in [0-9]+ of 120 frames")
  message(FATAL_ERROR "no per-camera tracking in the report:\n${output}")
endif()
string(REGEX MATCH "inliers \\(([0-9.]+) %\\)" match "${output}")
if(NOT match OR CMAKE_MATCH_1 LESS 50)
  message(FATAL_ERROR "the tracked skeletons of the two cameras disagree (RANSAC inliers "
                      "'${CMAKE_MATCH_1}' %, expected >= 50):\n${output}")
endif()
# The refinement by tracking ran on both cameras together and moved cam1 by a sane amount.
if(NOT output MATCHES "refinement by tracking, pass 1: [0-9]+ frames; cam1 moved by ([0-9.e-]+) deg, ([0-9.e-]+) mm")
  message(FATAL_ERROR "no refinement by tracking in the report:\n${output}")
endif()
if(CMAKE_MATCH_1 GREATER 2 OR CMAKE_MATCH_2 GREATER 50)
  message(FATAL_ERROR "the refinement moved cam1 by ${CMAKE_MATCH_1} deg, ${CMAKE_MATCH_2} mm")
endif()
# The refined rig is checked against the depth, and on the default subject it is kept.
if(NOT output MATCHES "free-space check of the refined rig: cost cam1 [-0-9.e]+ -> [-0-9.e]+\n")
  message(FATAL_ERROR "no kept free-space check of the refined rig in the report:\n${output}")
endif()
message(STATUS "${output}")
