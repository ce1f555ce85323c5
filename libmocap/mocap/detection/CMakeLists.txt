mocap_add_module(NAME detection
  SRCS part_forest.cc part_forest_io.cc part_forest_training.cc joint_proposals.cc pose_initialiser.cc pose_detector.cc shipped_forest.cc
  PUBLIC_LINK mocap_core mocap_io mocap_body
  PRIVATE_LINK mocap_render TBB::tbb Ceres::ceres)
# FindShippedForest: the installed copy (apps/CMakeLists.txt installs it) and the source tree's.
set_source_files_properties(shipped_forest.cc PROPERTIES COMPILE_DEFINITIONS
  "MOCAP_INSTALL_DATA_DIR=\"${CMAKE_INSTALL_FULL_DATADIR}/mocap\";MOCAP_SOURCE_DATA_DIR=\"${PROJECT_SOURCE_DIR}/data\"")

mocap_add_test(MODULE detection NAME part_forest_test SRCS part_forest_test.cc
               LINK mocap_detection mocap_render mocap_io)
# Part-centre proposals and the skeleton fit (docs/detection.md, "Part proposals and skeleton fit").
mocap_add_test(MODULE detection NAME joint_proposals_test
               SRCS joint_proposals_test.cc testing/detection_test_scene.cc
               LINK mocap_detection mocap_render mocap_io)
mocap_add_test(MODULE detection NAME pose_initialiser_test
               SRCS pose_initialiser_test.cc testing/detection_test_scene.cc
               LINK mocap_detection mocap_render mocap_io)
