# End-to-end tests over whole sequences and the installed package.
foreach(test_source install_test mocap_eval_test mocap_convert_test cli_body_test mocap_synth_test
    mocap_track_test mocap_track_recovery_test mocap_track_live_test mocap_calibrate_test
    mocap_scan_test
    output_safety_test mocap_export_test mocap_track_video_test input_limits_test
    cli_version_test)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${test_source}.cmake)
    add_test(NAME e2e/${test_source}
      COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBINARY_DIR=${PROJECT_BINARY_DIR}
              -P ${CMAKE_CURRENT_SOURCE_DIR}/${test_source}.cmake)
  endif()
endforeach()
# The glTF files of e2e/mocap_export_test through the Khronos validator and three.js (node; skips
# without node / npm; the packages are cached in <build>/npm-gltf).
if(TEST e2e/mocap_export_test)
  set_tests_properties(e2e/mocap_export_test PROPERTIES FIXTURES_SETUP export_outputs)
  add_test(NAME e2e/mocap_export_gltf_test
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/node/gltf_test.sh ${PROJECT_BINARY_DIR}/npm-gltf
            ${PROJECT_BINARY_DIR}/tests/mocap_export_test)
  set_tests_properties(e2e/mocap_export_gltf_test PROPERTIES FIXTURES_REQUIRED export_outputs
    SKIP_RETURN_CODE 77 TIMEOUT 900)
endif()
# mocap-view on the same result: errors and the page's structure (cmake), then a screenshot in
# headless Chromium (node + playwright-core; skips without /usr/bin/chromium, node or npm).
if(TEST e2e/mocap_export_test)
  add_test(NAME e2e/mocap_view_test
    COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBINARY_DIR=${PROJECT_BINARY_DIR}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/mocap_view_test.cmake)
  set_tests_properties(e2e/mocap_view_test PROPERTIES FIXTURES_REQUIRED export_outputs)
  add_test(NAME e2e/mocap_view_screenshot_test
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/node/viewer_test.sh ${PROJECT_BINARY_DIR}/npm-view
            ${PROJECT_BINARY_DIR}/tests/mocap_export_test ${PROJECT_BINARY_DIR}/bin/mocap-view
            ${PROJECT_BINARY_DIR}/tests/mocap_view_screenshot_test)
  set_tests_properties(e2e/mocap_view_screenshot_test PROPERTIES FIXTURES_REQUIRED export_outputs
    SKIP_RETURN_CODE 77 TIMEOUT 900)
endif()
# bench/robustness.sh on one short gentle cell (docs/robustness.md): the whole pipeline runs and
# the report has finite numbers and a loose error bound (skips without ../shared/data).
add_test(NAME e2e/robustness_smoke_test
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/robustness_smoke_test.sh ${PROJECT_SOURCE_DIR}
          ${PROJECT_BINARY_DIR})
# Sanitized code runs 4-9 times slower (docs/fuzzing.md): the hour every other test gets there.
if(MOCAP_SANITIZE)
  set(robustness_smoke_timeout 3600)
else()
  set(robustness_smoke_timeout 300)
endif()
set_tests_properties(e2e/robustness_smoke_test PROPERTIES SKIP_RETURN_CODE 77
                     TIMEOUT ${robustness_smoke_timeout})
