mocap_add_module(NAME synth
  SRCS kinect_noise.cc scene.cc simulator.cc part_training_data.cc
  PUBLIC_LINK mocap_core mocap_geometry mocap_io mocap_body mocap_render
  PRIVATE_LINK TBB::tbb)

mocap_add_test(MODULE synth NAME kinect_noise_test SRCS kinect_noise_test.cc LINK mocap_synth)
mocap_add_test(MODULE synth NAME scene_test SRCS scene_test.cc LINK mocap_synth)
mocap_add_test(MODULE synth NAME simulator_test SRCS simulator_test.cc LINK mocap_synth)
mocap_add_test(MODULE synth NAME part_training_data_test SRCS part_training_data_test.cc LINK mocap_synth)
