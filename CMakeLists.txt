cmake_minimum_required(VERSION 3.25)
project(otsimu VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(OTSIMU_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(OTSIMU_BUILD_TESTS "Build the Catch2 test suite" ON)
option(OTSIMU_BUILD_BENCHMARKS "Build the Google Benchmark speed checks" ON)
# libFuzzer harnesses (fuzz/): the libraries instrumented for coverage, ASan and UBSan; no tests,
# no CLI, no benchmarks. Clang only (libFuzzer is part of clang).
option(OTSIMU_FUZZ "Build the libFuzzer harnesses of fuzz/ (clang only) instead of the tests and the CLI" OFF)
if(OTSIMU_FUZZ AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "OTSIMU_FUZZ=ON needs clang (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}: configure with "
    "-DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14")
endif()

include(GNUInstallDirs)
include(cmake/OtsimuWarnings.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# Debian's mujocoConfig.cmake names /usr/include/libqhull_r, which no package installs: use the
# header and library directly instead of its imported target.
find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h REQUIRED)
find_library(MUJOCO_LIBRARY mujoco REQUIRED)
add_library(otsimu_mujoco INTERFACE)
target_include_directories(otsimu_mujoco SYSTEM INTERFACE ${MUJOCO_INCLUDE_DIR})
target_link_libraries(otsimu_mujoco INTERFACE ${MUJOCO_LIBRARY})
add_library(mujoco::mujoco ALIAS otsimu_mujoco)
set_target_properties(otsimu_mujoco PROPERTIES EXPORT_NAME mujoco)
find_package(yaml-cpp REQUIRED)
find_package(PNG REQUIRED)
find_package(Threads REQUIRED)
# The command line (bench/cli, header-only) and text formatting (bench/report, bench/cli).
find_package(CLI11 CONFIG REQUIRED)
find_package(fmt REQUIRED)
# JSON (bench/io/json.hpp: ordered_json), header only.
find_package(nlohmann_json 3.11 REQUIRED)
# HDF5 recordings (bench/io/hdf5_recording.cpp) through the C API. FindHDF5 test-compiles a C
# program, so C is enabled, though the project compiles no C. hdf5::hdf5 is visible to bench
# (which links it privately) and to the tests (which write small HDF5 files).
enable_language(C)
# Debian's shared libhdf5 loads libcurl, GnuTLS, OpenSSL, Kerberos and ~25 more libraries for its
# S3 driver: 10 ms of every otsimu command's start-up (`otsimu help`: 20 -> 10 ms). Its static
# archive (libhdf5-dev) links only the objects otsimu calls, and --as-needed then drops the
# libraries nothing references.
option(OTSIMU_HDF5_STATIC "Link Debian's static libhdf5.a (faster start-up of every command)" ON)
set(HDF5_USE_STATIC_LIBRARIES ${OTSIMU_HDF5_STATIC})
find_package(HDF5 REQUIRED COMPONENTS C)
if(OTSIMU_HDF5_STATIC)
  # FindHDF5's imported target names only libhdf5.a: its own dependencies go with it.
  set(otsimu_hdf5_deps ${HDF5_C_LIBRARIES})
  # (and the static libpthread / libdl stubs: glibc >= 2.34 has them in libc)
  list(FILTER otsimu_hdf5_deps EXCLUDE REGEX "lib(hdf5|pthread|dl)[.]a$")
  set_property(TARGET hdf5::hdf5 APPEND PROPERTY INTERFACE_LINK_LIBRARIES ${otsimu_hdf5_deps})
  add_link_options(LINKER:--as-needed)
endif()

# Paths the binaries need at run time (models, scenarios, the shared recordings for tests).
set(OTSIMU_SOURCE_DIR "${PROJECT_SOURCE_DIR}")

# The fuzz build compiles only the loaders (fuzz/CMakeLists.txt), not the libraries below.
if(OTSIMU_FUZZ)
  enable_testing()
  add_subdirectory(fuzz)
  return()
endif()

# Folder = library target; the link graph is the dependency direction of docs/DESIGN.md section 2:
#   fusion (Eigen) <- sensors (Eigen) <- sim (MuJoCo) <- bench (everything)
add_subdirectory(fusion)
add_subdirectory(sim)
add_subdirectory(bench)

# cmake --install and CPack (.deb): the otsimu command, the fusion and sim libraries with their
# headers and an otsimuConfig.cmake for find_package(otsimu).
include(cmake/OtsimuInstall.cmake)

if(OTSIMU_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
