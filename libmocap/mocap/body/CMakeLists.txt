# The built-in retarget maps are data files (data/retarget/<name>.yaml, the form a user writes),
# compiled in as raw strings so that no install path is needed at run time. Detection tries them
# in this order. Editing a file re-runs CMake.
set(MOCAP_RETARGET_MAPS mocap cc max mb makehuman)
set(retarget_inc "")
foreach(map IN LISTS MOCAP_RETARGET_MAPS)
  set(map_file ${PROJECT_SOURCE_DIR}/data/retarget/${map}.yaml)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${map_file})
  file(READ ${map_file} map_text)
  string(APPEND retarget_inc "    {\"${map}\", R\"mocap_map(${map_text})mocap_map\"},\n")
endforeach()
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/retarget_builtin_maps.inc
     CONTENT "${retarget_inc}" @ONLY)

# The template's joint offsets (data/joints/template_joint_offsets.csv, template_joints.h), compiled
# in the same way.
set(joint_offsets_file ${PROJECT_SOURCE_DIR}/data/joints/template_joint_offsets.csv)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${joint_offsets_file})
file(READ ${joint_offsets_file} joint_offsets_text)
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/template_joint_offsets.inc
     CONTENT "R\"mocap_csv(${joint_offsets_text})mocap_csv\"\n" @ONLY)

mocap_add_module(NAME body
  SRCS skeleton.cc body_model.cc skinning.cc body_shape.cc mesh_check.cc mesh_tools.cc template_body.cc template_joints.cc motion.cc builtin_motions.cc retarget.cc body_io.cc makehuman_import.cc
  PUBLIC_LINK mocap_core mocap_io
  PRIVATE_LINK TBB::tbb yaml-cpp nlohmann_json::nlohmann_json)
target_include_directories(mocap_body PRIVATE ${CMAKE_CURRENT_BINARY_DIR})

mocap_add_test(MODULE body NAME skeleton_test SRCS skeleton_test.cc LINK mocap_body)
mocap_add_test(MODULE body NAME skinning_test SRCS skinning_test.cc LINK mocap_body)
mocap_add_test(MODULE body NAME motion_test SRCS motion_test.cc LINK mocap_body)
mocap_add_test(MODULE body NAME body_io_test SRCS body_io_test.cc LINK mocap_body OpenMeshCore)
mocap_add_test(MODULE body NAME makehuman_import_test SRCS makehuman_import_test.cc LINK mocap_body)
mocap_add_test(MODULE body NAME builtin_motions_test SRCS builtin_motions_test.cc LINK mocap_body)
mocap_add_test(MODULE body NAME retarget_test SRCS retarget_test.cc LINK mocap_body)
mocap_add_test(MODULE body NAME body_shape_test SRCS body_shape_test.cc LINK mocap_body)
mocap_add_test(MODULE body NAME mesh_check_test SRCS mesh_check_test.cc LINK mocap_body)
mocap_add_test(MODULE body NAME template_body_test SRCS template_body_test.cc LINK mocap_body)
mocap_add_test(MODULE body NAME template_joints_test SRCS template_joints_test.cc LINK mocap_body)
mocap_add_test(MODULE body NAME mesh_tools_test SRCS mesh_tools_test.cc LINK mocap_body)
# Our motion BVH files load in three.js's BVHLoader (see io/bvh_threejs_test; skips without node).
if(MOCAP_BUILD_TESTS)
  add_executable(motion_bvh_threejs_writer motion_bvh_threejs_writer.cc)
  target_compile_options(motion_bvh_threejs_writer PRIVATE ${MOCAP_WARNING_FLAGS})
  target_link_libraries(motion_bvh_threejs_writer PRIVATE mocap_body glog::glog)
  set_target_properties(motion_bvh_threejs_writer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  add_test(NAME body/motion_bvh_threejs_test
    COMMAND sh ${PROJECT_SOURCE_DIR}/libmocap/mocap/io/bvh_threejs_test.sh ${PROJECT_BINARY_DIR}/npm
            ${PROJECT_BINARY_DIR}/tests/motion_bvh_threejs_body $<TARGET_FILE:motion_bvh_threejs_writer>)
  set_tests_properties(body/motion_bvh_threejs_test PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 400
                       RESOURCE_LOCK npm_three_bvh)  # shares <build>/npm with io/bvh_threejs_test
endif()
