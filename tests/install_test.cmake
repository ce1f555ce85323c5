# Installs the build tree into a scratch prefix, builds examples/link_mocap against it with
# find_package(mocap), runs it and checks that it wrote its picture.
set(work ${BINARY_DIR}/install_test)
file(REMOVE_RECURSE ${work})
file(MAKE_DIRECTORY ${work})

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE result OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT result EQUAL 0)
    message(FATAL_ERROR "failed: ${ARGN}\n${out}\n${err}")
  endif()
endfunction()

run(${CMAKE_COMMAND} --install ${BINARY_DIR} --prefix ${work}/prefix)
if(NOT EXISTS ${work}/prefix/lib/cmake/mocap/mocapConfig.cmake)
  message(FATAL_ERROR "the install has no lib/cmake/mocap/mocapConfig.cmake")
endif()
run(${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/link_mocap -B ${work}/build -G Ninja
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${work}/prefix)
run(${CMAKE_COMMAND} --build ${work}/build)
run(${work}/build/link_mocap ${work}/body.png)
if(NOT EXISTS ${work}/body.png)
  message(FATAL_ERROR "link_mocap did not write body.png")
endif()
message(STATUS "install test: the installed package links, renders and writes a PNG")

# The library driven as a user would (examples/track_sequence, examples/custom_term): built
# against the installed package, run on a short synthetic sequence.
run(${BINARY_DIR}/bin/mocap-synth --motion builtin:swing --out ${work}/seq --frames 12
    --noise kinect-v1 --seed 4)
set(ENV{MOCAP_DETECTOR} ${work}/prefix/share/mocap/parts.forest)
foreach(example track_sequence custom_term)
  run(${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/${example} -B ${work}/${example} -G Ninja
      -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${work}/prefix)
  run(${CMAKE_COMMAND} --build ${work}/${example})
endforeach()
run(${work}/track_sequence/track_sequence ${work}/seq ${work}/result)
file(READ ${work}/result/summary.json summary)
string(JSON frames GET "${summary}" frames)
if(NOT frames EQUAL 12)
  message(FATAL_ERROR "track_sequence: summary.json says ${frames} frames, expected 12")
endif()
# A marker 5 cm beside the head: the user's term must pull the tracked head towards it.
execute_process(COMMAND ${work}/custom_term/custom_term ${work}/seq ${work}/seq/truth/joints.csv
                        head 0.05
                RESULT_VARIABLE result OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT result EQUAL 0)
  message(FATAL_ERROR "custom_term failed:\n${out}\n${err}")
endif()
string(REGEX MATCH "head to its markers: ([0-9.]+) mm without the term, ([0-9.]+) mm with it"
       found "${out}")
if(NOT found)
  message(FATAL_ERROR "custom_term printed no distances:\n${out}")
endif()
set(without ${CMAKE_MATCH_1})
set(with ${CMAKE_MATCH_2})
message(STATUS "custom_term: head ${without} mm from its markers without the term, ${with} mm with")
if(NOT without GREATER 40 OR NOT with LESS 25)
  message(FATAL_ERROR "custom_term: the marker term did not pull the head (${without} -> ${with} mm)")
endif()
