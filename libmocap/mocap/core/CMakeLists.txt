mocap_add_module(NAME core
  SRCS camera.cc parallel.cc rotation.cc text.cc
  PUBLIC_LINK Eigen3::Eigen glog::glog
  PRIVATE_LINK TBB::tbb)

mocap_add_test(MODULE core NAME camera_test SRCS camera_test.cc LINK mocap_core)
mocap_add_test(MODULE core NAME rotation_test SRCS rotation_test.cc LINK mocap_core)
mocap_add_test(MODULE core NAME text_test SRCS text_test.cc LINK mocap_core)
mocap_add_test(MODULE core NAME parallel_test SRCS parallel_test.cc LINK mocap_core)
