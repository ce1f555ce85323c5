mocap_add_module(NAME energy
  SRCS polynomial_predictor.cc tracking_state.cc term.cc depth_term.cc extra_term.cc
       prior_terms.cc builtin_terms.cc solver.cc silhouette_term.cc rgb_term.cc
       twist_accumulator.cc term_check.cc
  PUBLIC_LINK mocap_core mocap_geometry mocap_body mocap_render mocap_preprocess
  PRIVATE_LINK opencv_core opencv_imgproc opencv_video TBB::tbb)

mocap_add_test(MODULE energy NAME polynomial_predictor_test SRCS polynomial_predictor_test.cc
  LINK mocap_energy)
mocap_add_test(MODULE energy NAME tracking_state_test
  SRCS tracking_state_test.cc testing/energy_test_scene.cc LINK mocap_energy)
mocap_add_test(MODULE energy NAME terms_test
  SRCS terms_test.cc testing/energy_test_scene.cc LINK mocap_energy)
mocap_add_test(MODULE energy NAME solver_test
  SRCS solver_test.cc testing/energy_test_scene.cc LINK mocap_energy)
mocap_add_test(MODULE energy NAME silhouette_term_test
  SRCS silhouette_term_test.cc testing/energy_test_scene.cc LINK mocap_energy)
mocap_add_test(MODULE energy NAME rgb_term_test
  SRCS rgb_term_test.cc testing/energy_test_scene.cc LINK mocap_energy)
