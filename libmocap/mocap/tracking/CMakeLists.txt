mocap_add_module(NAME tracking
  SRCS failure_detector.cc limb_check.cc tracker.cc sequence_tracker.cc overlay_writer.cc
  PUBLIC_LINK mocap_body mocap_core mocap_geometry mocap_energy mocap_preprocess mocap_io
              mocap_sensor mocap_detection
  PRIVATE_LINK opencv_core opencv_videoio)

mocap_add_test(MODULE tracking NAME failure_detector_test SRCS failure_detector_test.cc
  LINK mocap_tracking)
mocap_add_test(MODULE tracking NAME tracker_test
  SRCS tracker_test.cc ../energy/testing/energy_test_scene.cc LINK mocap_tracking)
mocap_add_test(MODULE tracking NAME sequence_tracker_test
  SRCS sequence_tracker_test.cc ../energy/testing/energy_test_scene.cc LINK mocap_tracking)
# Reads --overlay-video files back for tests/mocap_track_video_test.cmake.
if(MOCAP_BUILD_TESTS)
  add_executable(overlay_video_check overlay_video_check.cc)
  target_compile_options(overlay_video_check PRIVATE ${MOCAP_WARNING_FLAGS})
  target_link_libraries(overlay_video_check PRIVATE opencv_core opencv_imgcodecs opencv_videoio)
  set_target_properties(overlay_video_check PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
endif()
