mocap_add_module(NAME shape
  SRCS still_frames.cc scan_cloud.cc shape_fit.cc nonrigid_fit.cc rest_pose.cc scan.cc
       turn_frames.cc
  PUBLIC_LINK mocap_core mocap_geometry mocap_io mocap_body mocap_preprocess
  PRIVATE_LINK Ceres::ceres glog::glog)

mocap_add_test(MODULE shape NAME shape_fit_test SRCS shape_fit_test.cc LINK mocap_shape)
mocap_add_test(MODULE shape NAME still_frames_test SRCS still_frames_test.cc LINK mocap_shape)
mocap_add_test(MODULE shape NAME nonrigid_fit_test SRCS nonrigid_fit_test.cc LINK mocap_shape)
mocap_add_test(MODULE shape NAME rest_pose_test SRCS rest_pose_test.cc LINK mocap_shape)
mocap_add_test(MODULE shape NAME scan_cloud_test SRCS scan_cloud_test.cc LINK mocap_shape)
mocap_add_test(MODULE shape NAME turn_frames_test SRCS turn_frames_test.cc
  LINK mocap_shape mocap_io mocap_body mocap_synth)
mocap_add_test(MODULE shape NAME template_joints_makehuman_test
  SRCS template_joints_makehuman_test.cc LINK mocap_shape)
