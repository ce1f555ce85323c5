# End-to-end tests over whole sequences and the installed package.
foreach(test_source install_test mocap_eval_test mocap_convert_test cli_body_test mocap_synth_test
    mocap_track_test mocap_track_recovery_test mocap_calibrate_test mocap_scan_test
    input_limits_test)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${test_source}.cmake)
    add_test(NAME e2e/${test_source}
      COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBINARY_DIR=${PROJECT_BINARY_DIR}
              -P ${CMAKE_CURRENT_SOURCE_DIR}/${test_source}.cmake)
  endif()
endforeach()
