# Pure maths on timestamped samples: Eigen only. No MuJoCo, no YAML, no I/O.
file(GLOB_RECURSE OTSIMU_FUSION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(otsimu_fusion STATIC ${OTSIMU_FUSION_SOURCES})
add_library(otsimu::fusion ALIAS otsimu_fusion)
target_include_directories(otsimu_fusion PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/otsimu>)
set_target_properties(otsimu_fusion PROPERTIES EXPORT_NAME fusion)
target_link_libraries(otsimu_fusion PUBLIC Eigen3::Eigen)
otsimu_target_defaults(otsimu_fusion)
