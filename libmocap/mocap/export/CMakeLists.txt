mocap_add_module(NAME export
  SRCS zero_lag_filter.cc joint_angles.cc gltf_writer.cc exporter.cc viewer.cc
  PUBLIC_LINK mocap_body mocap_io mocap_core
  PRIVATE_LINK TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json)
# The viewer page's script, kept as a .js file and compiled in as a string.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/viewer_page.js MOCAP_VIEWER_PAGE_JS)
configure_file(viewer_page_js.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/mocap/export/viewer_page_js.h
               @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS viewer_page.js viewer_page_js.h.in)
target_include_directories(mocap_export PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)

mocap_add_test(MODULE export NAME zero_lag_filter_test SRCS zero_lag_filter_test.cc LINK mocap_export)
mocap_add_test(MODULE export NAME joint_angles_test SRCS joint_angles_test.cc LINK mocap_export)
mocap_add_test(MODULE export NAME gltf_writer_test SRCS gltf_writer_test.cc
  LINK mocap_export TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json)
# Reads mocap-export's files back with our readers for tests/mocap_export_test.cmake.
if(MOCAP_BUILD_TESTS)
  add_executable(export_check export_check.cc)
  target_compile_options(export_check PRIVATE ${MOCAP_WARNING_FLAGS})
  target_link_libraries(export_check PRIVATE mocap_export glog::glog)
  set_target_properties(export_check PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
endif()
