# A project outside otsimu's tree that uses the installed package (tests/package/consumer.sh).
cmake_minimum_required(VERSION 3.25)
project(otsimu_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(otsimu 0.1 REQUIRED)
add_executable(fusion_only fusion_only.cpp)
target_link_libraries(fusion_only PRIVATE otsimu::fusion)
add_executable(with_sim with_sim.cpp)
target_link_libraries(with_sim PRIVATE otsimu::sim)
