# mocap-view end to end (docs/outputs.md, "Viewer"), on the result of e2e/mocap_export_test: bad
# usage exits 2, bad input 1 with one line and leaves nothing behind, a page we did not write is
# never replaced; the page is one self-contained file (the generator tag, three.js as a data: URL
# module, the data inline, nothing fetched). e2e/mocap_view_screenshot_test renders it.
set(VIEW ${BINARY_DIR}/bin/mocap-view)
set(E ${BINARY_DIR}/tests/mocap_export_test)
set(TMP ${BINARY_DIR}/tests/mocap_view_test)
if(NOT EXISTS ${VIEW})
  message(FATAL_ERROR "${VIEW} is not built")
endif()
if(NOT EXISTS ${E}/r/joints.csv)
  message(FATAL_ERROR "run e2e/mocap_export_test first (its result is used here)")
endif()
file(REMOVE_RECURSE ${TMP})
file(MAKE_DIRECTORY ${TMP}/fail)
include(${SOURCE_DIR}/tests/e2e_expect.cmake)
function(expect code)
  expect_exit(${VIEW} mocap-view ${code} ${ARGN})
endfunction()
# A stand-in for three.js unless the build vendored it (the screenshot test uses the real one).
set(THREE ${BINARY_DIR}/share/mocap/three.module.min.js)
if(NOT EXISTS ${THREE})
  set(THREE ${TMP}/three.module.min.js)
  file(WRITE ${THREE} "export const three = 'stand-in';\n")
endif()
set(F ${TMP}/fail)

expect(2 ${E}/r)
expect(2 ${E}/r --out ${F}/view.txt --three ${THREE})
expect(1 ${TMP}/missing --out ${F}/a.html --three ${THREE})
expect(1 ${E}/r --out ${F}/a.html --three ${TMP}/no_three.js)
expect(1 ${E}/r --out ${F}/a.html --three ${E}/r/summary.json)  # not three.js
expect(1 ${E}/r --out ${F}/a.html --three ${THREE} --truth ${TMP}/no_seq)
expect(1 ${E}/r --out ${F}/a.html --three ${THREE} --body builtin:default)  # not its body
expect(1 ${E}/r --out ${F}/a.html --three ${THREE} --rig ${TMP}/no_rig.yaml)
file(WRITE ${F}/notes.html "<html><head><title>my notes</title></head></html>\n")
expect(1 ${E}/r --out ${F}/notes.html --three ${THREE})
file(GLOB left LIST_DIRECTORIES true ${F}/* ${F}/.*)
if(NOT left STREQUAL "${F}/notes.html")
  message(FATAL_ERROR "failed runs left behind:\n${left}")
endif()
file(READ ${F}/notes.html notes)
if(NOT notes MATCHES "my notes")
  message(FATAL_ERROR "a page we did not write was changed")
endif()

function(page out)
  execute_process(COMMAND ${VIEW} ${E}/r --out ${out} --three ${THREE} ${ARGN}
                  RESULT_VARIABLE rc ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "mocap-view ${ARGN}: exit ${rc}\n${err}")
  endif()
  message(STATUS "${err}")
  file(READ ${out} text)
  foreach(part "<meta name=\"generator\" content=\"libmocap mocap-view\">"
      "<script type=\"importmap\">{\"imports\": {\"three\": \"data:text/javascript;base64,"
      "<script id=\"mocap-data\" type=\"application/json\">{" "window.mocapViewer")
    string(FIND "${text}" "${part}" at)
    if(at EQUAL -1)
      message(FATAL_ERROR "${out}: no ${part}")
    endif()
  endforeach()
  # Self-contained: nothing is loaded from elsewhere.
  if(text MATCHES "<link|src=\"|https?://")
    message(FATAL_ERROR "${out}: refers to outside resources")
  endif()
  set(page_text "${text}" PARENT_SCOPE)
endfunction()
page(${TMP}/view.html --truth ${E}/seq)
if(NOT page_text MATCHES "\"cameras\":\\[{" OR NOT page_text MATCHES "\"mesh\":{" OR
   NOT page_text MATCHES "\"truth\":\"")
  message(FATAL_ERROR "view.html lacks the cameras, the mesh or the truth")
endif()
page(${TMP}/view.html --body none --rig none)  # replacing our own page
if(NOT page_text MATCHES "\"cameras\":\\[\\]" OR NOT page_text MATCHES "\"mesh\":null" OR
   NOT page_text MATCHES "\"truth\":null")
  message(FATAL_ERROR "--body none --rig none still has a mesh, cameras or truth")
endif()
