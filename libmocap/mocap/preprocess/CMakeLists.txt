mocap_add_module(NAME preprocess
  SRCS temporal_filter.cc background_model.cc floor_plane.cc preprocessor.cc capture_cylinder.cc
  PUBLIC_LINK mocap_core mocap_geometry)

mocap_add_test(MODULE preprocess NAME preprocessor_test SRCS preprocessor_test.cc
  LINK mocap_preprocess)
mocap_add_test(MODULE preprocess NAME capture_cylinder_test SRCS capture_cylinder_test.cc
  LINK mocap_preprocess)
