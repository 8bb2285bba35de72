include(${PROJECT_SOURCE_DIR}/cmake/PathtracerDependencies.cmake)

# The reference path tracer, as a library for its tests and the rlpg-render executable.
add_library(rlpg-pathtracer STATIC
  pathtracer/bvh.cpp
  pathtracer/image.cpp
  pathtracer/meshes.cpp
  pathtracer/mitsuba.cpp
  pathtracer/obj.cpp
  pathtracer/render.cpp
  pathtracer/scenes.cpp
  pathtracer/texture.cpp)
target_include_directories(rlpg-pathtracer PUBLIC pathtracer ${RLPG_STB_INCLUDE_DIR})
target_link_libraries(rlpg-pathtracer PUBLIC rlpg::rlpg ${RLPG_PATHTRACER_LIBRARIES}
  PRIVATE rlpg_project_options)

add_executable(rlpg-render pathtracer/main.cpp)
target_link_libraries(rlpg-render PRIVATE rlpg-pathtracer rlpg_project_options)

# The minimal recursive tracer: rlpg and GLM only.
add_library(rlpg-minimal-tracer INTERFACE)
target_include_directories(rlpg-minimal-tracer INTERFACE minimal)
target_link_libraries(rlpg-minimal-tracer INTERFACE rlpg::rlpg)
add_executable(rlpg-minimal minimal/main.cpp)
target_link_libraries(rlpg-minimal PRIVATE rlpg-minimal-tracer rlpg_project_options)
