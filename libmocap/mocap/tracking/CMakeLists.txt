mocap_add_module(NAME tracking
  SRCS failure_detector.cc tracker.cc sequence_tracker.cc overlay_writer.cc
  PUBLIC_LINK mocap_body mocap_core mocap_geometry mocap_energy mocap_preprocess mocap_io mocap_sensor
              mocap_detection)

mocap_add_test(MODULE tracking NAME failure_detector_test SRCS failure_detector_test.cc
  LINK mocap_tracking)
mocap_add_test(MODULE tracking NAME tracker_test
  SRCS tracker_test.cc ../energy/testing/energy_test_scene.cc LINK mocap_tracking)
