mocap_add_module(NAME calibration
  SRCS icp.cc free_space.cc world_frame.cc joint_pairs.cc rig_calibration.cc camera_joints.cc
  PUBLIC_LINK mocap_core mocap_geometry mocap_io mocap_preprocess mocap_detection mocap_tracking)

mocap_add_test(MODULE calibration NAME icp_test SRCS icp_test.cc LINK mocap_calibration mocap_io)
mocap_add_test(MODULE calibration NAME world_frame_test SRCS world_frame_test.cc
  LINK mocap_calibration mocap_io)
mocap_add_test(MODULE calibration NAME icp_render_test SRCS icp_render_test.cc
  LINK mocap_calibration mocap_io mocap_body mocap_render)
mocap_add_test(MODULE calibration NAME pipeline_test SRCS pipeline_test.cc
  LINK mocap_calibration mocap_io mocap_body mocap_render)
mocap_add_test(MODULE calibration NAME joint_pairs_test SRCS joint_pairs_test.cc
  LINK mocap_calibration)
mocap_add_test(MODULE calibration NAME rig_calibration_test SRCS rig_calibration_test.cc
  LINK mocap_calibration mocap_io mocap_body mocap_synth)
mocap_add_test(MODULE calibration NAME camera_joints_test SRCS camera_joints_test.cc
  LINK mocap_calibration mocap_io mocap_body mocap_synth)
mocap_add_test(MODULE calibration NAME free_space_test SRCS free_space_test.cc
  LINK mocap_calibration mocap_io mocap_body mocap_synth)
