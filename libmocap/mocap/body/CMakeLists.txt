mocap_add_module(NAME body
  SRCS skeleton.cc body_model.cc
  PUBLIC_LINK mocap_core
  PRIVATE_LINK)
