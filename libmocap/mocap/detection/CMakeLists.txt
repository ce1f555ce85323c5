mocap_add_module(NAME detection
  SRCS part_forest.cc
  PUBLIC_LINK mocap_core mocap_body
  PRIVATE_LINK mocap_io mocap_render TBB::tbb)

mocap_add_test(MODULE detection NAME part_forest_test SRCS part_forest_test.cc
               LINK mocap_detection mocap_render mocap_io)
