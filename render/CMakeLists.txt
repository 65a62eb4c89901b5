# klimt::render — offscreen rendering with OSMesa (OpenGL 3.3 core on llvmpipe), meshes through
# the one mesh loader of klimt::core (src/io/mesh_file.hpp: assimp, Coin3D) (simplified into levels of detail by meshoptimizer), PNG through libpng, MP4 through libavcodec/libavformat/libswscale, GIF by klimt itself.
# It sees only klimt's public headers; the core never includes GL.
#
# Link order matters: libOSMesa exports every gl* function, and a libGL linked before it makes
# glGetString return NULL (nothing renders). Nothing here links libGL.
pkg_check_modules(KLIMT_OSMESA REQUIRED IMPORTED_TARGET osmesa)
# GLOBAL: the render tests read videos back with libav* too.
pkg_check_modules(KLIMT_LIBAV REQUIRED IMPORTED_TARGET GLOBAL libavcodec libavformat libswscale libavutil)
find_package(PNG REQUIRED)
find_package(meshoptimizer REQUIRED CONFIG)  # Debian: libmeshoptimizer-dev

# The shaders live in render/shaders/*.vert|frag and are embedded into the library at build time,
# so that the binaries do not depend on the source tree.
set(KLIMT_SHADERS
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/scene.vert
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/scene.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/shadow.vert
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/shadow.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/sky.vert
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/sky.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/ground.vert
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/ground.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/line.vert
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/line.frag
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/post.vert
  ${CMAKE_CURRENT_SOURCE_DIR}/shaders/fxaa.frag
)
set(KLIMT_SHADERS_CPP ${CMAKE_CURRENT_BINARY_DIR}/shaders.cpp)
add_custom_command(
  OUTPUT ${KLIMT_SHADERS_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUT=${KLIMT_SHADERS_CPP} "-DSHADERS=${KLIMT_SHADERS}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_shaders.cmake
  DEPENDS ${KLIMT_SHADERS} ${CMAKE_CURRENT_SOURCE_DIR}/embed_shaders.cmake
  COMMENT "Embedding the render shaders"
  VERBATIM)

add_library(klimt_render
  frame.cpp
  camera.cpp
  mesh.cpp
  primitives.cpp
  renderer.cpp
  render_programs.cpp
  items.cpp
  shadows.cpp
  background.cpp
  overlays.cpp
  image.cpp
  font.cpp
  video.cpp
  gif.cpp
  ${KLIMT_SHADERS_CPP}
)
add_library(klimt::render ALIAS klimt_render)
target_include_directories(klimt_render PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                                               $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
                                        PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
target_compile_options(klimt_render PRIVATE ${KLIMT_WARNINGS})
target_compile_definitions(klimt_render PRIVATE GL_GLEXT_PROTOTYPES=1)
target_link_libraries(klimt_render
  PUBLIC klimt::core
  PRIVATE PkgConfig::KLIMT_OSMESA meshoptimizer::meshoptimizer PNG::PNG PkgConfig::KLIMT_LIBAV)
