# sensors: sensor models on a truth trajectory (Eigen only, so they run without MuJoCo).
file(GLOB OTSIMU_SENSORS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sensors/*.cpp)
add_library(otsimu_sensors STATIC ${OTSIMU_SENSORS_SOURCES})
add_library(otsimu::sensors ALIAS otsimu_sensors)
target_link_libraries(otsimu_sensors PUBLIC otsimu::fusion)
set_target_properties(otsimu_sensors PROPERTIES EXPORT_NAME sensors)
otsimu_target_defaults(otsimu_sensors)

# sim: the MuJoCo world, stage trajectories, ground truth, line of sight.
file(GLOB OTSIMU_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(otsimu_sim STATIC ${OTSIMU_SIM_SOURCES})
add_library(otsimu::sim ALIAS otsimu_sim)
target_link_libraries(otsimu_sim PUBLIC otsimu::sensors mujoco::mujoco)
# The model is looked up at run time (default_testbed_model_path): the source tree's, else the
# installed copy.
# Only on the file that uses them: a path on every command line would make each checkout's build
# miss the compiler cache.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/testbed.cpp PROPERTIES COMPILE_DEFINITIONS
  "OTSIMU_MODELS_DIR=\"${PROJECT_SOURCE_DIR}/models\";OTSIMU_INSTALLED_MODELS_DIR=\"${CMAKE_INSTALL_FULL_DATADIR}/otsimu/models\"")
set_target_properties(otsimu_sim PROPERTIES EXPORT_NAME sim)
otsimu_target_defaults(otsimu_sim)

# render: offscreen clips through OSMesa (only this target needs it).
file(GLOB OTSIMU_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/render/*.cpp)
if(OTSIMU_RENDER_SOURCES)
  # Loaded at run time by its SONAME (offscreen_context.cpp), not linked: every otsimu process
  # would otherwise load LLVM at start-up.
  find_library(OSMESA_LIBRARY OSMesa REQUIRED)
  execute_process(COMMAND readelf -d ${OSMESA_LIBRARY} OUTPUT_VARIABLE osmesa_dynamic RESULT_VARIABLE osmesa_rc)
  if(NOT osmesa_rc EQUAL 0 OR NOT osmesa_dynamic MATCHES "Library soname: \\[([^]]+)\\]")
    message(FATAL_ERROR "cannot read the SONAME of ${OSMESA_LIBRARY} with readelf (binutils)")
  endif()
  set(OTSIMU_OSMESA_SONAME ${CMAKE_MATCH_1})
  add_library(otsimu_render STATIC ${OTSIMU_RENDER_SOURCES})
  add_library(otsimu::render ALIAS otsimu_render)
  target_link_libraries(otsimu_render PUBLIC otsimu::sim PNG::PNG ${CMAKE_DL_LIBS})
  target_compile_definitions(otsimu_render PRIVATE OTSIMU_OSMESA_SONAME="${OTSIMU_OSMESA_SONAME}")
  otsimu_target_defaults(otsimu_render)
endif()
