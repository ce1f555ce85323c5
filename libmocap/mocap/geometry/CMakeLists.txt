# The geometry layer under the domain modules (docs/architecture.md): nearest neighbours (FLANN,
# and a uniform grid for point sets rebuilt at every use),
# absolute orientation, depth clouds and normals, binary morphology.
mocap_add_module(NAME geometry
  SRCS point_index.cc point_grid.cc absolute_orientation.cc depth_cloud.cc morphology.cc
  PUBLIC_LINK mocap_core
  PRIVATE_LINK flann::flann_cpp PkgConfig::LZ4)

mocap_add_test(MODULE geometry NAME absolute_orientation_test SRCS absolute_orientation_test.cc
  LINK mocap_geometry)
mocap_add_test(MODULE geometry NAME depth_cloud_test SRCS depth_cloud_test.cc LINK mocap_geometry)
mocap_add_test(MODULE geometry NAME point_index_test SRCS point_index_test.cc LINK mocap_geometry)
mocap_add_test(MODULE geometry NAME point_grid_test SRCS point_grid_test.cc LINK mocap_geometry)
mocap_add_test(MODULE geometry NAME morphology_test SRCS morphology_test.cc LINK mocap_geometry)
