mocap_add_module(NAME render
  SRCS renderer.cc
  PUBLIC_LINK mocap_core
  PRIVATE_LINK embree)

mocap_add_test(MODULE render NAME renderer_test SRCS renderer_test.cc LINK mocap_render)
