# libFuzzer harnesses, one per parser (docs/fuzzing.md). Each <parser>_fuzzer.cc defines
# LLVMFuzzerTestOneInput and is built twice:
# - with -DMOCAP_FUZZ=ON (clang): bin/fuzz_<parser>, a libFuzzer binary;
# - with the tests (any compiler): tests/fuzz_replay_<parser>, the same harness under a small main
#   that replays tests/corpus/<parser>/ (ctest fuzz/replay_<parser>), so every build runs the
#   seeds and every crash ever found again.
set(MOCAP_FUZZERS bvh rig_yaml csv frames_csv body_folder png oni forest retarget_map summary_json makehuman_target)

add_library(mocap_fuzz_util STATIC fuzz_util.cc)
target_compile_options(mocap_fuzz_util PRIVATE ${MOCAP_WARNING_FLAGS})
target_link_libraries(mocap_fuzz_util PUBLIC mocap_core)

# Extra libraries of a harness beyond the library itself.
set(MOCAP_FUZZ_LINK_png PNG::PNG)

foreach(parser ${MOCAP_FUZZERS})
  if(MOCAP_FUZZ)
    add_executable(fuzz_${parser} ${parser}_fuzzer.cc)
    target_compile_options(fuzz_${parser} PRIVATE ${MOCAP_WARNING_FLAGS})
    target_link_libraries(fuzz_${parser} PRIVATE mocap_fuzz_util mocap::mocap
                          ${MOCAP_FUZZ_LINK_${parser}})
    target_link_options(fuzz_${parser} PRIVATE -fsanitize=fuzzer)
  endif()
  if(MOCAP_BUILD_TESTS)
    add_executable(fuzz_replay_${parser} ${parser}_fuzzer.cc replay_main.cc)
    target_compile_options(fuzz_replay_${parser} PRIVATE ${MOCAP_WARNING_FLAGS})
    target_link_libraries(fuzz_replay_${parser} PRIVATE mocap_fuzz_util mocap::mocap
                          ${MOCAP_FUZZ_LINK_${parser}})
    set_target_properties(fuzz_replay_${parser} PROPERTIES
      RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
    add_test(NAME fuzz/replay_${parser}
             COMMAND fuzz_replay_${parser} ${PROJECT_SOURCE_DIR}/tests/corpus/${parser})
  endif()
endforeach()

# Writes the seeds no command-line tool writes (docs/fuzzing.md, "Seeds").
if(MOCAP_BUILD_TESTS)
  add_executable(fuzz_make_seeds make_seeds.cc)
  target_compile_options(fuzz_make_seeds PRIVATE ${MOCAP_WARNING_FLAGS})
  target_link_libraries(fuzz_make_seeds PRIVATE mocap::mocap)
  set_target_properties(fuzz_make_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
endif()
