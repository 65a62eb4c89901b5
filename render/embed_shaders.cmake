# Writes OUT, a C++ file that holds every file of SHADERS as a string constant named after the
# file (scene.vert -> klimt::render::shaders::scene_vert). Run by render/CMakeLists.txt.
set(body "// Generated from render/shaders by embed_shaders.cmake; do not edit.\n")
string(APPEND body "namespace klimt::render::shaders {\n")
foreach(shader IN LISTS SHADERS)
  get_filename_component(name ${shader} NAME)
  string(REPLACE "." "_" name ${name})
  file(READ ${shader} text)
  string(APPEND body "extern const char* const ${name};\nconst char* const ${name} = R\"klimt_glsl(${text})klimt_glsl\";\n")
endforeach()
string(APPEND body "}  // namespace klimt::render::shaders\n")
file(WRITE ${OUT} "${body}")
