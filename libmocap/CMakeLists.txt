# Modules in dependency order: a module uses only modules listed before it (DESIGN.md §2).
set(MOCAP_MODULES core geometry io sensor body render preprocess energy detection tracking
    calibration shape synth eval export)

if(MOCAP_BUILD_TESTS)
  add_library(mocap_test_main STATIC mocap/testing/test_main.cc mocap/testing/testing.cc)
  target_include_directories(mocap_test_main PUBLIC ${PROJECT_SOURCE_DIR}/libmocap)
  target_link_libraries(mocap_test_main PUBLIC GTest::gtest glog::glog Eigen3::Eigen)
endif()

foreach(module ${MOCAP_MODULES})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/mocap/${module}/CMakeLists.txt)
    add_subdirectory(mocap/${module})
  endif()
endforeach()

# The one public target: mocap::mocap links every module.
get_property(module_targets GLOBAL PROPERTY MOCAP_MODULE_TARGETS)
add_library(mocap INTERFACE)
target_link_libraries(mocap INTERFACE ${module_targets})
# A sanitized library needs the sanitizer runtimes in every program that links it (e2e/install_test
# builds an outside project against the installed package).
if(MOCAP_SANITIZE OR MOCAP_FUZZ)
  target_link_options(mocap INTERFACE -fsanitize=address,undefined)
endif()
add_library(mocap::mocap ALIAS mocap)
