find_package(benchmark REQUIRED)
add_executable(bench_fk bench_fk.cpp)
target_compile_options(bench_fk PRIVATE ${KLIMT_WARNINGS})
target_link_libraries(bench_fk PRIVATE klimt::core benchmark::benchmark)
target_compile_definitions(bench_fk PRIVATE KLIMT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  KLIMT_SHARED_ROBOTS="${KLIMT_SHARED_ROBOTS}")

add_executable(bench_dynamics bench_dynamics.cpp)
target_compile_options(bench_dynamics PRIVATE ${KLIMT_WARNINGS})
target_link_libraries(bench_dynamics PRIVATE klimt::core benchmark::benchmark)
target_compile_definitions(bench_dynamics PRIVATE KLIMT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  KLIMT_SHARED_ROBOTS="${KLIMT_SHARED_ROBOTS}")

add_executable(bench_sim bench_sim.cpp)
target_compile_options(bench_sim PRIVATE ${KLIMT_WARNINGS})
target_link_libraries(bench_sim PRIVATE klimt::core klimt::sim benchmark::benchmark)
target_compile_definitions(bench_sim PRIVATE KLIMT_SHARED_ROBOTS="${KLIMT_SHARED_ROBOTS}")

add_executable(bench_profiles bench_profiles.cpp)
target_compile_options(bench_profiles PRIVATE ${KLIMT_WARNINGS})
target_link_libraries(bench_profiles PRIVATE klimt::core benchmark::benchmark)

# klimt-compare: klimt side by side with Orocos KDL (found in the top-level CMakeLists.txt).
if(KLIMT_HAVE_KDL)
  message(STATUS "klimt-compare: Orocos KDL ${OROCOS_KDL_VERSION}, kdl_parser ${KDL_PARSER_LIBRARY}")
  add_executable(klimt-compare compare.cpp compare_sim.cpp)
  target_compile_options(klimt-compare PRIVATE ${KLIMT_WARNINGS})
  target_include_directories(klimt-compare SYSTEM PRIVATE ${KDL_PARSER_INCLUDE_DIR} ${KLIMT_TINYXML2_INCLUDE_DIR})
  target_include_directories(klimt-compare PRIVATE ${CMAKE_SOURCE_DIR}/src)
  target_link_libraries(klimt-compare PRIVATE klimt::core klimt::sim PkgConfig::KLIMT_BULLET PkgConfig::OROCOS_KDL
    ${KDL_PARSER_LIBRARY} urdfdom::urdfdom_model)
  # MuJoCo (Debian's libmujoco-dev), the peer of the simulation step; -lmujoco is all it needs.
  find_library(KLIMT_MUJOCO_LIBRARY mujoco)
  find_path(KLIMT_MUJOCO_INCLUDE_DIR mujoco/mujoco.h)
  if(KLIMT_MUJOCO_LIBRARY AND KLIMT_MUJOCO_INCLUDE_DIR)
    target_compile_definitions(klimt-compare PRIVATE KLIMT_HAVE_MUJOCO)
    target_link_libraries(klimt-compare PRIVATE ${KLIMT_MUJOCO_LIBRARY})
  endif()
  target_compile_definitions(klimt-compare PRIVATE KLIMT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    KLIMT_SHARED_ROBOTS="${KLIMT_SHARED_ROBOTS}")
  # Not a timing: the output of a short run must parse as JSON (peers' messages kept off stdout)
  # and hold every row with its validated peer (the program stops where a peer check fails).
  find_program(KLIMT_PYTHON3 python3)
  if(KLIMT_BUILD_TESTS AND KLIMT_PYTHON3)
    add_test(NAME bench_compare_json
             COMMAND sh -c "$<TARGET_FILE:klimt-compare> --json --robot panda --samples 5 | ${KLIMT_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_compare_json.py")
    set_tests_properties(bench_compare_json PROPERTIES TIMEOUT 300)
  endif()
else()
  message(STATUS "klimt-compare not built: needs Orocos KDL (pkg-config orocos-kdl: ${OROCOS_KDL_FOUND}) and "
    "kdl_parser (header: ${KDL_PARSER_INCLUDE_DIR}, library: ${KDL_PARSER_LIBRARY}, tinyxml2.h: "
    "${KLIMT_TINYXML2_INCLUDE_DIR}); apt-get install liborocos-kdl-dev libkdl-parser-dev")
endif()

add_executable(bench_trajectory bench_trajectory.cpp)
target_compile_options(bench_trajectory PRIVATE ${KLIMT_WARNINGS})
target_link_libraries(bench_trajectory PRIVATE klimt::core benchmark::benchmark)
target_compile_definitions(bench_trajectory PRIVATE KLIMT_SHARED_ROBOTS="${KLIMT_SHARED_ROBOTS}")

# Offscreen rendering (OSMesa/llvmpipe) and video encoding.
# Reading CAD geometry (issue 12): Coin3D's VRML/Inventor against assimp's STL of the same triangles.
add_executable(bench_cad bench_cad.cpp)
target_compile_options(bench_cad PRIVATE ${KLIMT_WARNINGS})
target_include_directories(bench_cad PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(bench_cad PRIVATE klimt::core assimp::assimp benchmark::benchmark)
target_compile_definitions(bench_cad PRIVATE KLIMT_SHARED_ROBOTS="${KLIMT_SHARED_ROBOTS}")

add_executable(bench_render bench_render.cpp)
target_compile_options(bench_render PRIVATE ${KLIMT_WARNINGS})
target_link_libraries(bench_render PRIVATE klimt::render benchmark::benchmark)
target_compile_definitions(bench_render PRIVATE KLIMT_SHARED_ROBOTS="${KLIMT_SHARED_ROBOTS}")

# Dynamic response testing (issue 13): --modes per operating point of a 7-DoF arm, a 10 s chirp of the Panda.
add_executable(bench_response bench_response.cpp)
target_compile_options(bench_response PRIVATE ${KLIMT_WARNINGS})
target_link_libraries(bench_response PRIVATE klimt::run benchmark::benchmark)
target_compile_definitions(bench_response PRIVATE KLIMT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  KLIMT_SHARED_ROBOTS="${KLIMT_SHARED_ROBOTS}")

# klimt serve over the wire (issue 16): bench/server/, built with the server.
if(KLIMT_HAVE_SERVER)
  add_subdirectory(server)
endif()

# Mesh colliders of convex pieces (issue 11): first decomposition against a load from the cache
# (the Robotiq 2F-85's collision meshes), and a UR5 + Robotiq step with hulls and with pieces.
add_executable(bench_decompose bench_decompose.cpp)
target_compile_options(bench_decompose PRIVATE ${KLIMT_WARNINGS})
target_include_directories(bench_decompose PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(bench_decompose PRIVATE klimt::core klimt::sim klimt::run benchmark::benchmark)
target_compile_definitions(bench_decompose PRIVATE KLIMT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  KLIMT_SHARED_ROBOTS="${KLIMT_SHARED_ROBOTS}")
