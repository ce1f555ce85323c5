# COLMAP-style helpers: one static library per module, tests beside the code registered as
# ctest "module/test_name".

set(MOCAP_WARNING_FLAGS -Wall -Wextra -Wno-unknown-pragmas)
set_property(GLOBAL PROPERTY MOCAP_MODULE_TARGETS "")

# mocap_add_module(NAME body SRCS a.cc b.cc PUBLIC_LINK mocap_core PRIVATE_LINK TBB::tbb)
function(mocap_add_module)
  cmake_parse_arguments(ARG "" "NAME" "SRCS;PUBLIC_LINK;PRIVATE_LINK" ${ARGN})
  set(target mocap_${ARG_NAME})
  add_library(${target} STATIC ${ARG_SRCS})
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/libmocap>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_options(${target} PRIVATE ${MOCAP_WARNING_FLAGS})
  target_link_libraries(${target} PUBLIC ${ARG_PUBLIC_LINK} PRIVATE ${ARG_PRIVATE_LINK})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${ARG_NAME})
  add_library(mocap::${ARG_NAME} ALIAS ${target})
  set_property(GLOBAL APPEND PROPERTY MOCAP_MODULE_TARGETS ${target})
  file(GLOB headers RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*.h)
  install(FILES ${headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/mocap/${ARG_NAME})
endfunction()

# mocap_add_test(MODULE body NAME skeleton_test SRCS skeleton_test.cc LINK mocap_body)
function(mocap_add_test)
  if(NOT MOCAP_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "MODULE;NAME" "SRCS;LINK" ${ARGN})
  set(target ${ARG_MODULE}_${ARG_NAME})
  add_executable(${target} ${ARG_SRCS})
  target_compile_options(${target} PRIVATE ${MOCAP_WARNING_FLAGS})
  target_link_libraries(${target} PRIVATE ${ARG_LINK} mocap_test_main GTest::gtest GTest::gmock)
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  add_test(NAME ${ARG_MODULE}/${ARG_NAME} COMMAND ${target}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  # Tests that read ../shared/data find it through this variable and skip without it.
  set_tests_properties(${ARG_MODULE}/${ARG_NAME} PROPERTIES
    ENVIRONMENT "MOCAP_SOURCE_DIR=${PROJECT_SOURCE_DIR};MOCAP_BINARY_DIR=${PROJECT_BINARY_DIR}")
endfunction()

# mocap_add_app(NAME mocap-body SRCS mocap_body.cc)
function(mocap_add_app)
  cmake_parse_arguments(ARG "" "NAME" "SRCS;LINK" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SRCS})
  target_compile_options(${ARG_NAME} PRIVATE ${MOCAP_WARNING_FLAGS})
  target_link_libraries(${ARG_NAME} PRIVATE mocap::mocap mocap_app_util CLI11::CLI11 ${ARG_LINK})
  install(TARGETS ${ARG_NAME} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()
