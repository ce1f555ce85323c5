# Every dependency comes from a Debian package (see scripts/setup for the list).
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(glog REQUIRED)
find_package(Ceres 2.1 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs video videoio calib3d)
find_package(embree 3.13 REQUIRED)
find_package(PNG REQUIRED)  # image_io decodes PNGs itself (its own error and warning handlers).
find_package(yaml-cpp REQUIRED)  # 0.7: target "yaml-cpp", no namespace.
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(TBB REQUIRED)
find_package(TinyGLTF REQUIRED)  # libtinygltf-dev: glTF export (export/gltf_writer.cc)
find_package(flann REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)  # FLANN's headers need lz4.
pkg_check_modules(OPENNI2 REQUIRED IMPORTED_TARGET libopenni2)  # OpenNI2 has only pkg-config.
if(MOCAP_BUILD_TESTS)
  find_package(GTest REQUIRED)
  # Only body/body_io_test: our mesh.ply read by OpenMesh (docs/architecture.md, "OpenMesh").
  find_package(OpenMesh REQUIRED)  # OpenMesh's config takes no version.
endif()
if(MOCAP_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()
