# libFuzzer targets (issue 17), built by scripts/fuzz.sh into build-fuzz/ with clang and
# -DKLIMT_FUZZ=ON: klimt_core plus the few sources the other readers need (the scene and sweep
# readers, the mesh loader), one program per reader. The normal build compiles targets.cpp into the
# regression replay instead (tests/unit/fuzz_replay_test.cpp).
find_package(assimp 5.2 REQUIRED CONFIG)
find_package(meshoptimizer REQUIRED CONFIG)
set(_src ${PROJECT_SOURCE_DIR}/src)
add_library(klimt_fuzz_readers STATIC
  ${_src}/io/scene_yaml.cpp
  ${_src}/sweep/path.cpp
  ${_src}/sweep/read.cpp
  ${_src}/sweep/build.cpp
  ${_src}/sweep/results.cpp
  ${_src}/sim/controller.cpp
  ${PROJECT_SOURCE_DIR}/render/mesh.cpp
  targets.cpp
)
target_include_directories(klimt_fuzz_readers PRIVATE ${_src} ${PROJECT_SOURCE_DIR}/render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(klimt_fuzz_readers PRIVATE ${KLIMT_WARNINGS})
target_link_libraries(klimt_fuzz_readers PUBLIC klimt::core PRIVATE yaml-cpp assimp::assimp meshoptimizer::meshoptimizer
                      nlohmann_json::nlohmann_json)

foreach(t urdf yaml_robot scene program expression mesh sweep cad)
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_link_libraries(fuzz_${t} PRIVATE klimt_fuzz_readers)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  set_target_properties(fuzz_${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
endforeach()
