# Benchmarks: Google Benchmark binaries in build/bin (never timed assertions in tests).
foreach(bench render_bench body_pictures energy_bench part_forest_bench detection_bench
    detection_pictures scan_eval preprocess_bench)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${bench}.cc)
    add_executable(${bench} ${bench}.cc)
    target_compile_options(${bench} PRIVATE ${MOCAP_WARNING_FLAGS})
    target_link_libraries(${bench} PRIVATE mocap::mocap benchmark::benchmark)
  endif()
endforeach()
foreach(pictures body_pictures detection_pictures scan_eval)
  if(TARGET ${pictures})
    target_link_libraries(${pictures} PRIVATE opencv_core opencv_imgproc opencv_imgcodecs)
  endif()
endforeach()
if(TARGET energy_bench)
  # The energy tests' scene (generated body, two-Kinect rig, rendered observations).
  target_sources(energy_bench PRIVATE ${PROJECT_SOURCE_DIR}/libmocap/mocap/energy/testing/energy_test_scene.cc)
endif()
