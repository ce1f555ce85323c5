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
