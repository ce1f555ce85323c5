# mocap-track end to end (docs/tracking.md): bad input exits 1 with one line, bad usage exits 2;
# a short synthetic wave (Kinect v1 noise) tracked from the true first pose with the true body
# stays within a joint-error bound measured with margin.
set(TRACK ${BINARY_DIR}/bin/mocap-track)
set(SYNTH ${BINARY_DIR}/bin/mocap-synth)
set(EVAL ${BINARY_DIR}/bin/mocap-eval)
set(TMP ${BINARY_DIR}/tests/mocap_track_test)
foreach(tool ${TRACK} ${SYNTH} ${EVAL})
  if(NOT EXISTS ${tool})
    message(FATAL_ERROR "${tool} is not built")
  endif()
endforeach()
file(REMOVE_RECURSE ${TMP})
file(MAKE_DIRECTORY ${TMP})
set(BODY --body ${TMP}/seq/truth/body)

execute_process(COMMAND ${SYNTH} --motion builtin:wave --out ${TMP}/seq --frames 20
                        --noise kinect-v1 --seed 3
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "mocap-synth failed (${rc}):\n${err}")
endif()

include(${SOURCE_DIR}/tests/e2e_expect.cmake)
function(expect code)
  expect_exit(${TRACK} mocap-track ${code} ${ARGN})
  set(output "${output}" PARENT_SCOPE)
endfunction()

expect(1 ${TMP}/missing_seq --out ${TMP}/r --init truth)
expect(1 ${TMP}/seq --out ${TMP}/r --init truth --cameras 0,7)
expect(1 ${TMP}/seq --out ${TMP}/r --init truth --frames 500:600)
expect(1 ${TMP}/seq --out ${TMP}/r --init auto --detector ${TMP}/no_forest.bin)
expect(1 ${TMP}/seq --out ${TMP}/r --init auto --detector ${TMP}/seq/rig.yaml)  # not a forest
expect(1 ${TMP}/seq --out ${TMP}/r --init truth --body ${TMP}/no_body)
expect(2 ${TMP}/seq --out ${TMP}/r --init truth --frames 5)
expect(2 ${TMP}/seq --out ${TMP}/r --init truth --frames 9:3)
expect(2 ${TMP}/seq --out ${TMP}/r --init truth --cameras a,b)
expect(2 ${TMP}/seq --out ${TMP}/r --init truth --cameras 0,0)
expect(2 ${TMP}/seq --out ${TMP}/r --init truth ${BODY} --weights no_such_term=1)
expect(2 ${TMP}/seq --out ${TMP}/r --init truth --weights extra)
expect(2 ${TMP}/seq --out ${TMP}/r --init truth --weights extra=-1)
expect(2 ${TMP}/seq --out ${TMP}/r --temporal cubic)
expect(2 ${TMP}/seq)
if(EXISTS ${TMP}/r)
  message(FATAL_ERROR "a failed run left ${TMP}/r behind")
endif()

expect(0 ${TMP}/seq --out ${TMP}/r ${BODY} --init truth --threads 1)
foreach(f joints.csv poses.csv summary.json motion.bvh)
  if(NOT EXISTS ${TMP}/r/${f})
    message(FATAL_ERROR "missing ${TMP}/r/${f}")
  endif()
endforeach()
file(READ ${TMP}/r/summary.json summary)
string(JSON frames GET "${summary}" frames)
if(NOT frames EQUAL 20)
  message(FATAL_ERROR "summary.json: frames = ${frames}, expected 20")
endif()

execute_process(COMMAND ${EVAL} --result ${TMP}/r --truth ${TMP}/seq --json ${TMP}/eval.json
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "mocap-eval failed (${rc}):\n${err}")
endif()
file(READ ${TMP}/eval.json metrics)
string(JSON mpjpe GET "${metrics}" mpjpe_mm)
string(JSON ratio0 GET "${metrics}" effective_ratio 0)
message(STATUS "two cameras: mpjpe ${mpjpe} mm, effective ratio (camera 0) ${ratio0}")
if(NOT mpjpe LESS 10)
  message(FATAL_ERROR "mean joint error ${mpjpe} mm, expected < 10 mm")
endif()
if(NOT ratio0 GREATER 0.7)
  message(FATAL_ERROR "effective ratio of camera 0 ${ratio0}, expected > 0.7")
endif()

# --init auto (the default) with the shipped detector: the same bound.
expect(0 ${TMP}/seq --out ${TMP}/ra ${BODY} --threads 1)
execute_process(COMMAND ${EVAL} --result ${TMP}/ra --truth ${TMP}/seq --json ${TMP}/eval_auto.json
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "mocap-eval failed (${rc}):\n${err}")
endif()
file(READ ${TMP}/eval_auto.json metrics)
string(JSON mpjpe GET "${metrics}" mpjpe_mm)
message(STATUS "--init auto: mpjpe ${mpjpe} mm")
if(NOT mpjpe LESS 10)
  message(FATAL_ERROR "--init auto: mean joint error ${mpjpe} mm, expected < 10 mm")
endif()

# Progress with stderr not a terminal (docs/outputs.md): at least the last line (count, rate, time
# taken) and the brief report; with --quiet the report alone.
execute_process(COMMAND ${TRACK} ${TMP}/seq --out ${TMP}/rp ${BODY} --init truth --frames 0:4 --threads 1
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT err MATCHES "(^|\n)mocap-track: 4/4 frames, [0-9.]+ fps, took [0-9]+:[0-9][0-9]\n")
  message(FATAL_ERROR "mocap-track 2>log: exit ${rc}, expected a progress line with frames and "
                      "fps:\n${err}")
endif()
execute_process(COMMAND ${TRACK} ${TMP}/seq --out ${TMP}/rq ${BODY} --init truth --frames 0:4 --threads 1
                        --quiet
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR err MATCHES "fps" OR NOT err MATCHES "^mocap-track: [^\n]+\n$")
  message(FATAL_ERROR "mocap-track --quiet: exit ${rc}, expected the brief report alone:\n${err}")
endif()
file(READ ${TMP}/rq/joints.csv quiet_joints)
file(READ ${TMP}/rp/joints.csv progress_joints)
if(NOT quiet_joints STREQUAL progress_joints)
  message(FATAL_ERROR "--quiet changed joints.csv")
endif()

# One camera, a sub-range and the overlay pictures: still a complete result.
expect(0 ${TMP}/seq --out ${TMP}/r1 ${BODY} --init truth --cameras 0 --frames 5:15 --temporal linear
       --overlay ${TMP}/overlay)
if(NOT EXISTS ${TMP}/overlay/cam0/000014.png OR NOT EXISTS ${TMP}/overlay/cam0/color_000014.png
   OR EXISTS ${TMP}/overlay/cam1)
  message(FATAL_ERROR "--overlay: expected ${TMP}/overlay/cam0/000014.png and color_000014.png "
                      "only")
endif()
file(READ ${TMP}/r1/summary.json summary)
string(JSON frames GET "${summary}" frames)
if(NOT frames EQUAL 10)
  message(FATAL_ERROR "--frames 5:15: frames = ${frames}, expected 10")
endif()
