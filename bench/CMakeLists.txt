# bench: scenarios, runner, Monte Carlo, metrics, reports, tuning. Depends on everything above.
file(GLOB OTSIMU_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(otsimu_bench STATIC ${OTSIMU_BENCH_SOURCES})
add_library(otsimu::bench ALIAS otsimu_bench)
target_link_libraries(otsimu_bench PUBLIC otsimu::sim yaml-cpp PNG::PNG Threads::Threads)
if(TARGET otsimu::render)
  target_link_libraries(otsimu_bench PUBLIC otsimu::render)
  target_compile_definitions(otsimu_bench PUBLIC OTSIMU_HAVE_RENDER=1)
endif()
target_compile_definitions(otsimu_bench PUBLIC OTSIMU_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  OTSIMU_VERSION_STRING="${PROJECT_VERSION}")
otsimu_target_defaults(otsimu_bench)
# HDF5 recordings (hdf5_recording.cpp, the C API; found in the top CMakeLists.txt). Private: the
# header exposes no HDF5 types.
target_link_libraries(otsimu_bench PRIVATE hdf5::hdf5)

file(GLOB OTSIMU_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
if(OTSIMU_CLI_SOURCES)
  add_executable(otsimu ${OTSIMU_CLI_SOURCES})
  target_link_libraries(otsimu PRIVATE otsimu::bench)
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
    otsimu_target_defaults(${name})
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/benchmarks)
  endforeach()
endif()
