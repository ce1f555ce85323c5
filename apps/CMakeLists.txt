# Thin command-line tools: parse flags -> Options -> library call -> write (DESIGN.md §7).
add_library(mocap_app_util STATIC app_util.cc)
target_include_directories(mocap_app_util PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(mocap_app_util PRIVATE ${MOCAP_WARNING_FLAGS})
target_link_libraries(mocap_app_util PUBLIC mocap::mocap CLI11::CLI11)
# --version: the project's version and `git describe` of the source at configure time (without
# git: the build date, app_util.cc).
find_package(Git QUIET)
set(MOCAP_BUILD_ID "")
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty --tags
                  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE MOCAP_BUILD_ID
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(MOCAP_BUILD_ID)
    set(MOCAP_BUILD_ID "git ${MOCAP_BUILD_ID}")
  endif()
endif()
set_property(SOURCE app_util.cc APPEND PROPERTY COMPILE_DEFINITIONS
  MOCAP_VERSION="${PROJECT_VERSION}" MOCAP_BUILD_ID="${MOCAP_BUILD_ID}")
# The shipped detector forest (--init auto) beside the installed tools.
if(EXISTS ${PROJECT_SOURCE_DIR}/data/detector/parts.forest)
  install(FILES ${PROJECT_SOURCE_DIR}/data/detector/parts.forest
          DESTINATION ${CMAKE_INSTALL_DATADIR}/mocap)
endif()

# Each tool is listed here once its source exists.
foreach(app mocap_body mocap_synth mocap_convert mocap_track mocap_eval mocap_calibrate mocap_scan
    mocap_train_detector mocap_export mocap_view)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${app}.cc)
    string(REPLACE "_" "-" app_name ${app})
    mocap_add_app(NAME ${app_name} SRCS ${app}.cc)
  endif()
endforeach()
# mocap-track's live options live beside it.
target_sources(mocap-track PRIVATE track_live.cc)

# mocap-view embeds three.js's ES module build, vendored from npm into <build>/share/mocap (beside
# bin/, where the tool looks) at build time; installed beside the installed tools.
option(MOCAP_VENDOR_THREE "Fetch three.js from npm for mocap-view at build time" ON)
set(MOCAP_THREE_VERSION 0.160.0)
if(MOCAP_VENDOR_THREE AND TARGET mocap-view)
  add_custom_target(vendor_three ALL
    COMMAND sh ${PROJECT_SOURCE_DIR}/cmake/vendor_three.sh ${PROJECT_BINARY_DIR}/npm-three
            ${MOCAP_THREE_VERSION} ${PROJECT_BINARY_DIR}/share/mocap
    BYPRODUCTS ${PROJECT_BINARY_DIR}/share/mocap/three.module.min.js
    COMMENT "" VERBATIM)
  install(FILES ${PROJECT_BINARY_DIR}/share/mocap/three.module.min.js
                ${PROJECT_BINARY_DIR}/share/mocap/three.LICENSE
          DESTINATION ${CMAKE_INSTALL_DATADIR}/mocap OPTIONAL)
endif()

mocap_add_test(MODULE apps NAME app_util_test SRCS app_util_test.cc LINK mocap_app_util)
