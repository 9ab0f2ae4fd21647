# libFuzzer harnesses (OTSIMU_FUZZ=ON, clang only): one executable per fuzz_*.cpp, built with
# -fsanitize=fuzzer,address,undefined over the loaders they fuzz (instrumented with
# fuzzer-no-link by otsimu_target_defaults). Only those sources are compiled, not the project's
# libraries (the filters, MuJoCo, rendering): the cold build stays a few minutes. Each is a ctest entry with the label `fuzz` that runs
# it over its seed corpus (fuzz/corpus/<name>/, read only: new inputs go to the build tree) for a
# short budget. README, "Fuzzing", says how to run one longer; fuzz/EXECUTIONS.md records runs.
# The loaders and what they call. A harness that fails to link names what to add here.
add_library(otsimu_fuzz_loaders STATIC
  ${PROJECT_SOURCE_DIR}/bench/io/did_you_mean.cpp
  ${PROJECT_SOURCE_DIR}/bench/io/hdf5_layout.cpp
  ${PROJECT_SOURCE_DIR}/bench/io/hdf5_recording.cpp
  ${PROJECT_SOURCE_DIR}/bench/io/json.cpp
  ${PROJECT_SOURCE_DIR}/bench/io/column_mapping.cpp
  ${PROJECT_SOURCE_DIR}/bench/io/recording_io.cpp
  ${PROJECT_SOURCE_DIR}/bench/io/recording_text.cpp
  ${PROJECT_SOURCE_DIR}/bench/report/regression_check.cpp
  ${PROJECT_SOURCE_DIR}/bench/studies/replay_calibration.cpp
  ${PROJECT_SOURCE_DIR}/bench/scenario/archive.cpp
  ${PROJECT_SOURCE_DIR}/bench/scenario/config_node.cpp
  ${PROJECT_SOURCE_DIR}/bench/scenario/scenario.cpp
  ${PROJECT_SOURCE_DIR}/bench/scenario/yaml_strict.cpp
  ${PROJECT_SOURCE_DIR}/fusion/filters/noise.cpp
  ${PROJECT_SOURCE_DIR}/sim/sensors/imu_model.cpp
  ${PROJECT_SOURCE_DIR}/sim/sensors/occlusion.cpp
  ${PROJECT_SOURCE_DIR}/sim/sensors/ots_model.cpp
  ${PROJECT_SOURCE_DIR}/sim/sensors/stream.cpp
  ${PROJECT_SOURCE_DIR}/sim/sensors/stream_writer.cpp
  ${PROJECT_SOURCE_DIR}/sim/recorded_motion.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/recorded_source_unavailable.cpp)
target_include_directories(otsimu_fuzz_loaders PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(otsimu_fuzz_loaders PUBLIC Eigen3::Eigen yaml-cpp nlohmann_json::nlohmann_json PRIVATE hdf5::hdf5)
otsimu_target_defaults(otsimu_fuzz_loaders)

file(GLOB OTSIMU_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
set(OTSIMU_FUZZ_SECONDS 20 CACHE STRING "Budget of each fuzz ctest entry [s]")
foreach(src ${OTSIMU_FUZZ_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE otsimu_fuzz_loaders)
  target_compile_definitions(${name} PRIVATE OTSIMU_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer
    -fno-sanitize-recover=undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  set(work ${CMAKE_CURRENT_BINARY_DIR}/work/${name})
  # sh: $1 harness, $2 work dir (new inputs, artifacts), $3 seconds, $4 corpus, $5 reproducers
  # of fixed findings (fuzz/regressions/<name>/, when there are any).
  add_test(NAME fuzz.${name}
    COMMAND sh -c "mkdir -p \"$2/new\" && cd \"$2\" && r=\"$5\" && { [ -d \"$r\" ] || r=; } && \
exec \"$1\" -max_total_time=$3 -rss_limit_mb=2048 -timeout=1 -print_final_stats=1 -artifact_prefix=\"$2/\" \
\"$2/new\" \"$4\" $r" sh
      $<TARGET_FILE:${name}> ${work} ${OTSIMU_FUZZ_SECONDS} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}
      ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT 300)
endforeach()
target_link_libraries(fuzz_hdf5_recording PRIVATE hdf5::hdf5)
