mocap_add_module(NAME io
  SRCS file_util.cc atomic_output.cc csv.cc image_io.cc rig_io.cc motion_csv.cc sequence.cc bvh.cc
    result_io.cc c3d.cc opensim_files.cc ply.cc joint_stream.cc
  PUBLIC_LINK mocap_core
  PRIVATE_LINK opencv_core opencv_imgcodecs PNG::PNG yaml-cpp nlohmann_json::nlohmann_json)

mocap_add_test(MODULE io NAME bvh_test SRCS bvh_test.cc LINK mocap_io)
# Our BVH files must load in a standard importer: three.js's BVHLoader under node (skips when node
# or npm / the three package are unavailable; three is cached in the build folder).
if(MOCAP_BUILD_TESTS)
  add_executable(bvh_threejs_writer bvh_threejs_writer.cc)
  target_compile_options(bvh_threejs_writer PRIVATE ${MOCAP_WARNING_FLAGS})
  target_link_libraries(bvh_threejs_writer PRIVATE mocap_io glog::glog)
  set_target_properties(bvh_threejs_writer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  set(cmu_dir ${PROJECT_SOURCE_DIR}/../shared/data/motion/cmu)
  set(cmu_inputs)
  foreach(clip cc_002_01 max_131_01 mb_01_01)
    if(EXISTS ${cmu_dir}/${clip}.bvh)
      list(APPEND cmu_inputs ${cmu_dir}/${clip}.bvh)
    endif()
  endforeach()
  add_test(NAME io/bvh_threejs_test
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/bvh_threejs_test.sh ${PROJECT_BINARY_DIR}/npm
            ${PROJECT_BINARY_DIR}/tests/bvh_threejs_io $<TARGET_FILE:bvh_threejs_writer> ${cmu_inputs})
  # Both three.js BVH tests install into <build>/npm: never at the same time (a half-installed
  # three under ctest -j).
  set_tests_properties(io/bvh_threejs_test PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 400
                       RESOURCE_LOCK npm_three_bvh)
endif()

mocap_add_test(MODULE io NAME csv_test SRCS csv_test.cc LINK mocap_io)
mocap_add_test(MODULE io NAME image_io_test SRCS image_io_test.cc LINK mocap_io PNG::PNG)
mocap_add_test(MODULE io NAME rig_io_test SRCS rig_io_test.cc LINK mocap_io)
mocap_add_test(MODULE io NAME motion_csv_test SRCS motion_csv_test.cc LINK mocap_io)
mocap_add_test(MODULE io NAME sequence_test SRCS sequence_test.cc LINK mocap_io)
mocap_add_test(MODULE io NAME atomic_output_test SRCS atomic_output_test.cc LINK mocap_io)
mocap_add_test(MODULE io NAME result_io_test SRCS result_io_test.cc LINK mocap_io)
mocap_add_test(MODULE io NAME joint_stream_test SRCS joint_stream_test.cc LINK mocap_io nlohmann_json::nlohmann_json)
mocap_add_test(MODULE io NAME c3d_test SRCS c3d_test.cc LINK mocap_io)
mocap_add_test(MODULE io NAME opensim_files_test SRCS opensim_files_test.cc LINK mocap_io)
mocap_add_test(MODULE io NAME ply_test SRCS ply_test.cc LINK mocap_io)
