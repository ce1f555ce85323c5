# Live tracking without a device (docs/live.md, issue 18): a simulated 3-s wave replayed at three
# times its speed (--replay-realtime --replay-speed 3, so that the tracker cannot keep up; started
# from the truth so that the first frame's detection does not take the whole clip) with
#  - frames dropped, never queued: every frame is tracked or listed once as dropped, and the
#    capture-to-joints latency stays within a bound set by the tracker's own time per frame;
#  - every captured frame recorded (--record), the dropped ones too, with the source's depth;
#  - one JSON line of joints on stdout per tracked frame (--stream stdout);
#  - a result that mocap-eval accepts (dropped frames are skipped frames, not errors);
# and the usage errors of the live options.
include(${SOURCE_DIR}/tests/e2e_expect.cmake)
set(TRACK ${BINARY_DIR}/bin/mocap-track)
set(SYNTH ${BINARY_DIR}/bin/mocap-synth)
set(EVAL ${BINARY_DIR}/bin/mocap-eval)
set(TMP ${BINARY_DIR}/tests/mocap_track_live_test)
foreach(tool ${TRACK} ${SYNTH} ${EVAL})
  if(NOT EXISTS ${tool})
    message(FATAL_ERROR "${tool} is not built")
  endif()
endforeach()
file(REMOVE_RECURSE ${TMP})
file(MAKE_DIRECTORY ${TMP})

expect_exit(${SYNTH} mocap-synth 0 --motion builtin:wave --out ${TMP}/seq --frames 90
            --noise kinect-v1 --seed 7)
expect_exit(${TRACK} mocap-track 0 ${TMP}/seq --out ${TMP}/result --body ${TMP}/seq/truth/body
            --init truth --threads 2 --replay-realtime --replay-speed 3 --record ${TMP}/recorded
            --stream stdout --quiet)
set(stream "${output}")

file(READ ${TMP}/result/summary.json summary)
string(JSON frames GET "${summary}" frames)
string(JSON captured GET "${summary}" live frames_captured)
string(JSON dropped GET "${summary}" live frames_dropped)
string(JSON latency_median GET "${summary}" live latency_ms median)
string(JSON latency_p95 GET "${summary}" live latency_ms p95)
string(JSON track_p95 GET "${summary}" ms_per_frame p95)
string(JSON num_skipped LENGTH "${summary}" skipped_frames)
message(STATUS "live: ${frames} tracked, ${dropped} of ${captured} dropped, latency median "
               "${latency_median} p95 ${latency_p95} ms, tracking p95 ${track_p95} ms")
if(NOT captured EQUAL 90)
  message(FATAL_ERROR "live: ${captured} frames captured, expected all 90")
endif()
if(NOT dropped GREATER 0)
  message(FATAL_ERROR "live: nothing dropped at 3x speed (${frames} frames tracked)")
endif()
# Every frame is tracked or skipped once (dropped, or before the first detection).
math(EXPR accounted "${frames} + ${num_skipped}")
if(NOT accounted EQUAL 90)
  message(FATAL_ERROR "live: ${frames} tracked + ${num_skipped} skipped != 90 frames")
endif()
set(num_dropped_listed 0)
math(EXPR last "${num_skipped} - 1")
foreach(k RANGE ${last})
  string(JSON reason GET "${summary}" skipped_frames ${k} reason)
  if(reason MATCHES "^dropped: ")
    math(EXPR num_dropped_listed "${num_dropped_listed} + 1")
  endif()
endforeach()
if(NOT num_dropped_listed EQUAL dropped)
  message(FATAL_ERROR "live: ${num_dropped_listed} frames listed as dropped, summary says ${dropped}")
endif()
# Not queued: a frame waits in the one slot at most while the frame before it is tracked, so its
# latency is at most two frames' tracking (plus the scheduling of a shared machine). A queue at 3x
# speed would make the latency grow with every frame, to seconds.
string(REGEX REPLACE "\\..*" "" latency_p95_int "${latency_p95}")
string(REGEX REPLACE "\\..*" "" track_p95_int "${track_p95}")
math(EXPR bound "2 * ${track_p95_int} + 200")
if(latency_p95_int GREATER bound)
  message(FATAL_ERROR "live: latency p95 ${latency_p95} ms above ${bound} ms (2 x the tracking "
                      "p95 ${track_p95} ms + 200): frames are queueing")
endif()

# One JSON line per tracked frame on stdout, each with the 15 joints.
string(REGEX MATCHALL "{\"frame\":[0-9]+[^\n]*\n" lines "${stream}")
list(LENGTH lines num_lines)
if(NOT num_lines EQUAL frames)
  message(FATAL_ERROR "live: ${num_lines} stream lines for ${frames} tracked frames:\n${stream}")
endif()
list(GET lines 0 first_line)
string(JSON num_joints LENGTH "${first_line}" joints)
string(JSON head_y GET "${first_line}" joints head 1)
if(NOT num_joints EQUAL 15 OR head_y LESS 1.0)
  message(FATAL_ERROR "live: stream line with ${num_joints} joints, head at y ${head_y}: ${first_line}")
endif()

# The recording holds all 90 frames of both cameras, with the same depth images as the source.
foreach(camera cam0 cam1)
  file(GLOB recorded ${TMP}/recorded/${camera}/depth/*.png)
  list(LENGTH recorded num_recorded)
  if(NOT num_recorded EQUAL 90)
    message(FATAL_ERROR "live: ${num_recorded} recorded ${camera} depth images, expected 90")
  endif()
  foreach(frame 000000 000045 000089)
    file(SHA256 ${TMP}/seq/${camera}/depth/${frame}.png source_hash)
    file(SHA256 ${TMP}/recorded/${camera}/depth/${frame}.png recorded_hash)
    if(NOT source_hash STREQUAL recorded_hash)
      message(FATAL_ERROR "live: recorded ${camera} frame ${frame} differs from the source's")
    endif()
  endforeach()
endforeach()
# The recording is a sequence of ours: it can be tracked like any other.
expect_exit(${TRACK} mocap-track 0 ${TMP}/recorded --out ${TMP}/recorded_result --frames 0:5
            --body ${TMP}/seq/truth/body --init auto --quiet)
expect_exit(${EVAL} mocap-eval 0 --result ${TMP}/result --truth ${TMP}/seq)

# Usage: the live options need each other (exit 2), a camera that is not there is bad input.
expect_exit(${TRACK} mocap-track 2 ${TMP}/seq --live --out ${TMP}/bad)
expect_exit(${TRACK} mocap-track 2 --out ${TMP}/bad)
expect_exit(${TRACK} mocap-track 2 ${TMP}/seq --record ${TMP}/bad_rec --out ${TMP}/bad)
expect_exit(${TRACK} mocap-track 2 ${TMP}/seq --stream tcp:9000 --out ${TMP}/bad)
expect_exit(${TRACK} mocap-track 2 --live --replay-realtime --out ${TMP}/bad)
# Recording into what is not ours is refused, and nothing is lost.
file(MAKE_DIRECTORY ${TMP}/foreign)
file(WRITE ${TMP}/foreign/notes.txt "a user's file\n")
expect_exit(${TRACK} mocap-track 1 ${TMP}/seq --replay-realtime --record ${TMP}/foreign
            --out ${TMP}/bad --body ${TMP}/seq/truth/body)
if(NOT EXISTS ${TMP}/foreign/notes.txt OR EXISTS ${TMP}/bad/summary.json)
  message(FATAL_ERROR "live: a refused recording folder lost a file or left a result")
endif()
# No depth camera on a test machine: one line saying so.
expect_exit(${TRACK} mocap-track 1 --live --out ${TMP}/bad)
