# Installation and packaging. Another CMake project uses the installed tree with
#   find_package(otsimu 0.1 REQUIRED)
#   target_link_libraries(app PRIVATE otsimu::fusion)   # the fusion core: Eigen only
#   target_link_libraries(app PRIVATE otsimu::sim)      # + sensor models and the MuJoCo testbed
# (tests/package/ builds such a consumer against a fresh install). `cpack -G DEB` in the build
# folder makes a Debian package of the same tree.
include(CMakePackageConfigHelpers)

set(OTSIMU_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/otsimu)
install(TARGETS otsimu_fusion otsimu_sensors otsimu_sim otsimu_mujoco EXPORT otsimuTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/otsimu)
if(TARGET otsimu)
  install(TARGETS otsimu RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT bin)
endif()
# Headers keep their folders, so that #include "fusion/so3.hpp" works as in the tree.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/fusion DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/otsimu COMPONENT dev
        FILES_MATCHING PATTERN "*.hpp")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/sim DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/otsimu COMPONENT dev
        FILES_MATCHING PATTERN "*.hpp" PATTERN "render" EXCLUDE)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/models DESTINATION ${CMAKE_INSTALL_DATADIR}/otsimu COMPONENT bin)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scenarios DESTINATION ${CMAKE_INSTALL_DATADIR}/otsimu COMPONENT bin)
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT bin)

install(EXPORT otsimuTargets NAMESPACE otsimu:: DESTINATION ${OTSIMU_CMAKE_DIR} COMPONENT dev)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/otsimuConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/otsimuConfig.cmake INSTALL_DESTINATION ${OTSIMU_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/otsimuConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/otsimuConfig.cmake ${PROJECT_BINARY_DIR}/otsimuConfigVersion.cmake
        DESTINATION ${OTSIMU_CMAKE_DIR} COMPONENT dev)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME otsimu)
set(CPACK_PACKAGE_VENDOR "otsimu")
set(CPACK_PACKAGE_CONTACT "otsimu maintainers <otsimu@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Simulation testbed for optical tracking through occlusion with IMU fusion")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)  # the run-time libraries, from dpkg-shlibdeps
# What a consumer of the headers and static libraries needs to compile and link.
# libOSMesa is loaded at run time by `render` (dlopen, which dpkg-shlibdeps cannot see); ffmpeg
# encodes the clips.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "libeigen3-dev (>= 3.4), libmujoco-dev (>= 2.2.2), libosmesa6")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "ffmpeg")
include(CPack)
