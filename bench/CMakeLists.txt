# Benchmarks: Google Benchmark binaries in build/bin (never timed assertions in tests).
foreach(bench render_bench)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${bench}.cc)
    add_executable(${bench} ${bench}.cc)
    target_compile_options(${bench} PRIVATE ${MOCAP_WARNING_FLAGS})
    target_link_libraries(${bench} PRIVATE mocap::mocap benchmark::benchmark)
  endif()
endforeach()
