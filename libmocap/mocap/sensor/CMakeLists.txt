mocap_add_module(NAME sensor
  SRCS frame_source.cc live_source.cc oni_writer.cc openni_source.cc oni_convert.cc
  PUBLIC_LINK mocap_core mocap_io
  PRIVATE_LINK PkgConfig::OPENNI2)

mocap_add_test(MODULE sensor NAME frame_source_test SRCS frame_source_test.cc LINK mocap_sensor)
mocap_add_test(MODULE sensor NAME oni_test SRCS oni_test.cc LINK mocap_sensor)
mocap_add_test(MODULE sensor NAME live_source_test SRCS live_source_test.cc LINK mocap_sensor)
