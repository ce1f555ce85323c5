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
    mocap_train_detector mocap_export)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${app}.cc)
    string(REPLACE "_" "-" app_name ${app})
    mocap_add_app(NAME ${app_name} SRCS ${app}.cc)
  endif()
endforeach()
