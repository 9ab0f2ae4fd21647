# bench: the harness around the fusion core, in rooms (depends on everything above):
#   scenario/  the scenario schema and its strict YAML loader
#   eval/      the one scorer, metrics, the Monte Carlo runner and its shards
#   studies/   tune, replay of real recordings, clips, sweeps
#   report/    every command's JSON, CSV, tables and figures, and --check
#   io/        recordings and stream files, JSON, output folders
#   cli/       one thin file per command on CLI11 (the otsimu_cli library; main.cpp is the executable)
set(OTSIMU_BENCH_ROOMS scenario eval studies report io)
set(OTSIMU_BENCH_SOURCES)
foreach(room ${OTSIMU_BENCH_ROOMS})
  file(GLOB room_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${room}/*.cpp)
  list(APPEND OTSIMU_BENCH_SOURCES ${room_sources})
endforeach()
add_library(otsimu_bench STATIC ${OTSIMU_BENCH_SOURCES})
add_library(otsimu::bench ALIAS otsimu_bench)
target_link_libraries(otsimu_bench PUBLIC otsimu::sim yaml-cpp Threads::Threads nlohmann_json::nlohmann_json PRIVATE fmt::fmt)
# The figures (report/plot*.cpp): cairo with its PNG, PDF and SVG output, text in DejaVu Sans
# found through fontconfig (libcairo2-dev, fonts-dejavu-core). Public: the tests read the PNGs
# back with cairo.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo>=1.16 cairo-png cairo-pdf cairo-svg cairo-ft fontconfig)
target_link_libraries(otsimu_bench PUBLIC PkgConfig::CAIRO)
if(TARGET otsimu::render)
  target_link_libraries(otsimu_bench PUBLIC otsimu::render)
  target_compile_definitions(otsimu_bench PUBLIC OTSIMU_HAVE_RENDER=1)
endif()
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/eval/shard.cpp PROPERTIES COMPILE_DEFINITIONS
  "OTSIMU_VERSION_STRING=\"${PROJECT_VERSION}\"")
otsimu_target_defaults(otsimu_bench)
# HDF5 recordings (hdf5_recording.cpp, the C API; found in the top CMakeLists.txt). Private: the
# header exposes no HDF5 types.
target_link_libraries(otsimu_bench PRIVATE hdf5::hdf5)

# The commands (CLI11) in a library of their own, so that the tests parse command lines through
# the real declarations (tests/bench/cli_test.cpp); main.cpp alone makes the executable.
file(GLOB OTSIMU_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
list(FILTER OTSIMU_CLI_SOURCES EXCLUDE REGEX "/main\\.cpp$")
if(OTSIMU_CLI_SOURCES)
  add_library(otsimu_cli STATIC ${OTSIMU_CLI_SOURCES})
  target_link_libraries(otsimu_cli PUBLIC otsimu::bench CLI11::CLI11 PRIVATE fmt::fmt)
  otsimu_target_defaults(otsimu_cli)
  add_executable(otsimu ${CMAKE_CURRENT_SOURCE_DIR}/cli/main.cpp)
  target_link_libraries(otsimu PRIVATE otsimu_cli)
  otsimu_target_defaults(otsimu)
  set_target_properties(otsimu PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
endif()

# Speed checks (Google Benchmark): one executable per file in bench/benchmarks/.
if(OTSIMU_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  file(GLOB OTSIMU_BENCHMARK_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/benchmarks/*.cpp)
  foreach(src ${OTSIMU_BENCHMARK_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE otsimu::bench benchmark::benchmark)
    target_compile_definitions(${name} PRIVATE OTSIMU_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    otsimu_target_defaults(${name})
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/benchmarks)
  endforeach()
endif()
