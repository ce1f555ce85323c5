mocap_add_module(NAME tracking
  SRCS failure_detector.cc
  PUBLIC_LINK mocap_body mocap_core)

mocap_add_test(MODULE tracking NAME failure_detector_test SRCS failure_detector_test.cc
  LINK mocap_tracking)
