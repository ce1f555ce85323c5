# Automatic (re-)initialisation end to end (docs/tracking.md, issue: pose detection): with the
# shipped detector forest and --init auto, a 3-s wave (Kinect v1 noise)
#  - in which the person leaves every camera's view for a second (frames 30-59) is tracked again
#    within 5 frames of coming back: frames 65-89 within a joint-error bound, a re-initialisation
#    at frame 60 listed in summary.json; the frames of the empty room are skipped (with a
#    reason), without joints;
#  - in which camera cam1 goes dark for 20 frames (30-49) keeps being tracked by cam0 and is
#    within the bound from frame 55 on;
#  - in which the person walks out of view (below) is skipped from then on, cheaply.
set(TRACK ${BINARY_DIR}/bin/mocap-track)
set(SYNTH ${BINARY_DIR}/bin/mocap-synth)
set(EVAL ${BINARY_DIR}/bin/mocap-eval)
set(TMP ${BINARY_DIR}/tests/mocap_track_recovery_test)
foreach(tool ${TRACK} ${SYNTH} ${EVAL})
  if(NOT EXISTS ${tool})
    message(FATAL_ERROR "${tool} is not built")
  endif()
endforeach()
if(NOT EXISTS ${SOURCE_DIR}/data/detector/parts.forest)
  message(FATAL_ERROR "the shipped detector forest data/detector/parts.forest is missing")
endif()
file(REMOVE_RECURSE ${TMP})
file(MAKE_DIRECTORY ${TMP})

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${ARGN}: exit ${rc}\n${out}${err}")
  endif()
endfunction()

function(check_recovery name from bound)
  run(${TRACK} ${TMP}/${name} --out ${TMP}/${name}_result --body ${TMP}/${name}/truth/body
      --init auto --threads 1)
  run(${EVAL} --result ${TMP}/${name}_result --truth ${TMP}/${name} --frames ${from}:
      --json ${TMP}/${name}_eval.json)
  file(READ ${TMP}/${name}_eval.json metrics)
  string(JSON mpjpe GET "${metrics}" mpjpe_mm)
  file(READ ${TMP}/${name}_result/summary.json summary)
  string(JSON reinit GET "${summary}" reinit_frames)
  string(JSON failed GET "${summary}" failed_frames)
  message(STATUS "${name}: frames ${from}-89 mpjpe ${mpjpe} mm; re-initialised ${reinit}")
  if(NOT mpjpe LESS ${bound})
    message(FATAL_ERROR "${name}: mean joint error ${mpjpe} mm from frame ${from}, expected < "
                        "${bound} mm (failed frames ${failed}, re-initialised ${reinit})")
  endif()
  set(reinit "${reinit}" PARENT_SCOPE)
endfunction()

# The frames a run skipped (summary.json skipped_frames) into `skipped` in the caller's scope;
# fails when one of them at or after frame `from` was skipped for a reason not matching `pattern`.
function(read_skipped name from pattern)
  file(READ ${TMP}/${name}_result/summary.json summary)
  string(JSON num_skipped LENGTH "${summary}" skipped_frames)
  set(frames "")
  if(num_skipped GREATER 0)
    math(EXPR last "${num_skipped} - 1")
    foreach(k RANGE ${last})
      string(JSON frame GET "${summary}" skipped_frames ${k} frame)
      string(JSON reason GET "${summary}" skipped_frames ${k} reason)
      if(frame GREATER_EQUAL ${from} AND NOT reason MATCHES "${pattern}")
        message(FATAL_ERROR "${name}: frame ${frame} skipped for \"${reason}\"")
      endif()
      list(APPEND frames ${frame})
    endforeach()
  endif()
  set(skipped "${frames}" PARENT_SCOPE)
endfunction()

run(${SYNTH} --motion builtin:wave --out ${TMP}/absent --frames 90 --noise kinect-v1 --seed 4
    --absent 30:60)
check_recovery(absent 65 20)
string(FIND "${reinit}" "60" at)
if(at EQUAL -1)
  message(FATAL_ERROR "absent: no re-initialisation at frame 60 (re-initialised ${reinit})")
endif()
# Nobody in view is an answer: every frame of the empty room is skipped with a reason, and none
# has joints (frame 30 included: the first empty frame is not solved either).
read_skipped(absent 0 "nobody")
file(STRINGS ${TMP}/absent_result/joints.csv rows REGEX "^[0-9]+,")
foreach(frame RANGE 30 59)
  list(FIND skipped ${frame} found)
  if(found EQUAL -1)
    message(FATAL_ERROR "absent: frame ${frame} (nobody in view) is not skipped (${skipped})")
  endif()
  list(FILTER rows EXCLUDE REGEX "^${frame},")
endforeach()
list(LENGTH rows num_rows)
if(NOT num_rows EQUAL 900)  # 60 frames x 15 joints: the frames with the person, none invented
  message(FATAL_ERROR "absent: joints.csv has ${num_rows} rows outside frames 30-59, expected 900")
endif()
# The whole clip evaluates (the skipped frames are not an error, and are counted).
run(${EVAL} --result ${TMP}/absent_result --truth ${TMP}/absent)

run(${SYNTH} --motion builtin:wave --out ${TMP}/dark --frames 90 --noise kinect-v1 --seed 4
    --dark cam1=30:50)
check_recovery(dark 55 20)

# A person walking out of the rig's view (CMU cc_006_10, dribbling forward, uncentred: past the
# cameras by frame ~36 and beside them from then on, seen at an image border by one camera only):
# tracked while in view, then every frame skipped as "nobody in the capture volume" without
# joints and without a detection (which would cost ~20 tracked frames each). Needs the shared data.
set(walkout_clip ${SOURCE_DIR}/../shared/data/motion/cmu/cc_006_10.bvh)
if(EXISTS ${walkout_clip})
  run(${SYNTH} --motion ${walkout_clip} --out ${TMP}/walkout --frames 60 --noise kinect-v1
      --seed 3)
  run(${TRACK} ${TMP}/walkout --out ${TMP}/walkout_result --body ${TMP}/walkout/truth/body
      --init auto --threads 1)
  run(${EVAL} --result ${TMP}/walkout_result --truth ${TMP}/walkout --frames 0:30
      --json ${TMP}/walkout_eval.json)
  file(READ ${TMP}/walkout_eval.json metrics)
  string(JSON mpjpe GET "${metrics}" mpjpe_mm)
  if(NOT mpjpe LESS 20)
    message(FATAL_ERROR "walkout: mean joint error ${mpjpe} mm over frames 0-29, expected < 20")
  endif()
  read_skipped(walkout 45 "nobody in the capture volume")
  file(STRINGS ${TMP}/walkout_result/joints.csv rows REGEX "^[0-9]+,")
  foreach(frame RANGE 45 59)
    list(FIND skipped ${frame} found)
    if(found EQUAL -1)
      message(FATAL_ERROR "walkout: frame ${frame} (out of view) is not skipped (${skipped})")
    endif()
    string(REGEX MATCH "(^|;)${frame}," has_joints "${rows}")
    if(has_joints)
      message(FATAL_ERROR "walkout: frame ${frame} (out of view) has joints")
    endif()
  endforeach()
  list(LENGTH skipped num_skipped)
  message(STATUS "walkout: frames 0-29 mpjpe ${mpjpe} mm; ${num_skipped} frames skipped")
else()
  message(STATUS "walkout: ${walkout_clip} missing, skipped")
endif()
