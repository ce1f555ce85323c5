# Nothing a user owns is ever lost (issue 15, docs/architecture.md "Outputs"): the reproductions
# of the issue's data-loss cases and exit codes, each a regression test.
set(BIN ${BINARY_DIR}/bin)
set(TMP ${BINARY_DIR}/tests/output_safety_test)
foreach(tool mocap-track mocap-synth mocap-eval mocap-calibrate mocap-body mocap-scan)
  if(NOT EXISTS ${BIN}/${tool})
    message(FATAL_ERROR "${tool} is not built")
  endif()
endforeach()
file(REMOVE_RECURSE ${TMP})
file(MAKE_DIRECTORY ${TMP})
include(${SOURCE_DIR}/tests/e2e_expect.cmake)

function(expect_file path contents)
  if(NOT EXISTS ${path})
    message(FATAL_ERROR "${path} is gone")
  endif()
  file(READ ${path} found)
  if(NOT found STREQUAL contents)
    message(FATAL_ERROR "${path} was changed: '${found}'")
  endif()
endfunction()

expect_exit(${BIN}/mocap-synth mocap-synth 0 --motion builtin:wave --out ${TMP}/seq --frames 6
            --noise none)
function(track code)
  expect_exit(${BIN}/mocap-track mocap-track ${code} ${TMP}/seq --init truth
              --body ${TMP}/seq/truth/body --iterations 3 ${ARGN})
endfunction()

# 1. A folder that merely holds a summary.json is not a result folder of ours.
file(MAKE_DIRECTORY ${TMP}/p)
file(WRITE ${TMP}/p/summary.json "{}")
file(WRITE ${TMP}/p/thesis.tex "x")
track(1 --out ${TMP}/p)
expect_file(${TMP}/p/thesis.tex "x")
# ... and a real result with a file a user added to it is not replaced either.
track(0 --out ${TMP}/r/)  # 7. a trailing slash
track(0 --out ${TMP}/r)   # our own result is replaced
file(WRITE ${TMP}/r/notes.txt "mine")
track(1 --out ${TMP}/r)
expect_file(${TMP}/r/notes.txt "mine")
file(REMOVE ${TMP}/r/notes.txt)

# 8. A stale temporary of a writer that died is removed by the next run (pid 4194300 is above
# Linux's default pid range, so no process has it).
file(MAKE_DIRECTORY ${TMP}/.r.mocap-tmp.4194300.0)
file(WRITE ${TMP}/.r.mocap-tmp.4194300.0/.mocap-temporary "4194300")
track(0 --out ${TMP}/r)
if(EXISTS ${TMP}/.r.mocap-tmp.4194300.0)
  message(FATAL_ERROR "the stale temporary of a dead writer was left behind")
endif()
file(GLOB leftovers ${TMP}/.r.* ${TMP}/.p.*)
if(leftovers)
  message(FATAL_ERROR "temporaries left beside the outputs: ${leftovers}")
endif()

# 2. mocap-synth replaces its own sequence, never a folder another tool wrote (a converted
# recording: rig.yaml and frames of its own), nor one a user added files to.
expect_exit(${BIN}/mocap-synth mocap-synth 0 --motion builtin:wave --out ${TMP}/seq2 --frames 3
            --noise none)
expect_exit(${BIN}/mocap-synth mocap-synth 0 --motion builtin:wave --out ${TMP}/seq2 --frames 4
            --noise none)
file(STRINGS ${TMP}/seq2/cam0/frames.csv rows)
list(LENGTH rows count)
if(NOT count EQUAL 5)
  message(FATAL_ERROR "mocap-synth over its own sequence: ${count} rows in frames.csv, expected 5")
endif()
file(MAKE_DIRECTORY ${TMP}/recording/cam0)
file(WRITE ${TMP}/recording/rig.yaml "fps: 30\n")
file(WRITE ${TMP}/recording/cam0/frames.csv "index,timestamp_us,depth,color\n")
expect_exit(${BIN}/mocap-synth mocap-synth 1 --motion builtin:wave --out ${TMP}/recording
            --frames 3 --noise none)
expect_file(${TMP}/recording/rig.yaml "fps: 30\n")
file(WRITE ${TMP}/seq2/my_notes.txt "keep")
expect_exit(${BIN}/mocap-synth mocap-synth 1 --motion builtin:wave --out ${TMP}/seq2 --frames 3
            --noise none)
expect_file(${TMP}/seq2/my_notes.txt "keep")

# 3. mocap-calibrate --out over a file that is not a rig of its own; mocap-eval --json over the
# result it reads.
file(WRITE ${TMP}/notes.txt "my notes")
expect_exit(${BIN}/mocap-calibrate mocap-calibrate 1 ${TMP}/seq --out ${TMP}/notes.txt)
expect_file(${TMP}/notes.txt "my notes")
file(READ ${TMP}/r/joints.csv joints_before)
expect_exit(${BIN}/mocap-eval mocap-eval 1 --result ${TMP}/r --truth ${TMP}/seq
            --json ${TMP}/r/joints.csv)
expect_file(${TMP}/r/joints.csv "${joints_before}")
expect_exit(${BIN}/mocap-eval mocap-eval 1 --result ${TMP}/r --truth ${TMP}/seq
            --chart ${TMP}/notes.txt)
expect_exit(${BIN}/mocap-eval mocap-eval 0 --result ${TMP}/r --truth ${TMP}/seq
            --json ${TMP}/eval.json --chart ${TMP}/chart.png)
expect_exit(${BIN}/mocap-eval mocap-eval 0 --result ${TMP}/r --truth ${TMP}/seq
            --json ${TMP}/eval.json --chart ${TMP}/chart.png)  # ours: replaced
file(WRITE ${TMP}/body_notes/readme.txt "x")
expect_exit(${BIN}/mocap-body mocap-body 1 export builtin:default --out ${TMP}/body_notes)
expect_file(${TMP}/body_notes/readme.txt "x")
expect_exit(${BIN}/mocap-scan mocap-scan 1 ${TMP}/seq --out ${TMP}/body_notes)

# 11. A result scored against another recording is refused (or, asked for, compared with a
# warning).
expect_exit(${BIN}/mocap-eval mocap-eval 1 --result ${TMP}/r --truth ${TMP}/seq2)
expect_exit(${BIN}/mocap-eval mocap-eval 0 --result ${TMP}/r --truth ${TMP}/seq2
            --allow-other-sequence)

# 9. Bad usage exits 2, before any work.
track(2 --out ${TMP}/r --weights nosuchterm=1)
track(2 --out ${TMP}/r --weights depth=-1)
expect_exit(${BIN}/mocap-synth mocap-synth 2 --motion builtin:wave --out ${TMP}/s3 --shape height=-1)
expect_exit(${BIN}/mocap-synth mocap-synth 2 --motion builtin:wave --out ${TMP}/s3 --seed -1)
expect_exit(${BIN}/mocap-body mocap-body 2 export builtin:default --out ${TMP}/b3 --shape height=-1)
expect_exit(${BIN}/mocap-calibrate mocap-calibrate 2 ${TMP}/seq --out ${TMP}/rig.yaml --joints cam0)
# 12. An output inside a folder output that is replaced whole: refused before any work (the
# staging found the overlay's files foreign at the end and lost the run; a scan's --pose inside
# its body folder made the next scan refuse the folder).
track(2 --out ${TMP}/t4 --overlay ${TMP}/t4/pictures)
track(2 --out ${TMP}/t4 --overlay-video ${TMP}/t4/fit.mp4)
track(2 --out ${TMP}/t4/../t4/ --overlay ${TMP}/t4)
track(2 --out ${TMP}/o4/result --overlay ${TMP}/o4)
track(2 --out ${TMP}/t4 --overlay ${TMP}/o4 --overlay-video ${TMP}/o4/fit.mp4)
expect_exit(${BIN}/mocap-scan mocap-scan 2 ${TMP}/seq --out ${TMP}/t4 --pose ${TMP}/t4/pose.csv)
expect_exit(${BIN}/mocap-scan mocap-scan 2 ${TMP}/seq --out ${TMP}/t4 --cloud ${TMP}/t4/c/x.ply)
# Side by side is fine, and a name that only starts like the folder is not inside it.
track(0 --out ${TMP}/t4 --overlay ${TMP}/t4-pictures)
if(NOT EXISTS ${TMP}/t4/summary.json OR NOT EXISTS ${TMP}/t4-pictures/cam0/000000.png)
  message(FATAL_ERROR "a run with the pictures beside its result did not write both")
endif()
file(REMOVE_RECURSE ${TMP}/t4 ${TMP}/t4-pictures)
foreach(path ${TMP}/s3 ${TMP}/b3 ${TMP}/rig.yaml ${TMP}/t4 ${TMP}/o4)
  if(EXISTS ${path})
    message(FATAL_ERROR "a refused run wrote ${path}")
  endif()
endforeach()
message(STATUS "output safety: every case refused or replaced as it should be")
