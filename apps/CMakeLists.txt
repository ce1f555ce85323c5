# Thin command-line tools: parse flags -> Options -> library call -> write (DESIGN.md §7).
add_library(mocap_app_util STATIC app_util.cc)
target_include_directories(mocap_app_util PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(mocap_app_util PRIVATE ${MOCAP_WARNING_FLAGS})
target_link_libraries(mocap_app_util PUBLIC mocap::mocap CLI11::CLI11)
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
