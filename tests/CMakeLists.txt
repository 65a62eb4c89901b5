find_package(GTest REQUIRED)
include(GoogleTest)

# klimt_test(NAME [TIMEOUT SECONDS] SOURCES...): a GoogleTest program whose tests ctest discovers,
# each with the given timeout (the default is ctest's own).
function(klimt_test name)
  cmake_parse_arguments(KT "" "TIMEOUT" "" ${ARGN})
  add_executable(${name} ${KT_UNPARSED_ARGUMENTS})
  target_compile_options(${name} PRIVATE ${KLIMT_WARNINGS})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE klimt::core nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    KLIMT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    KLIMT_SHARED_ROBOTS="${KLIMT_SHARED_ROBOTS}"
    KLIMT_CLI="$<TARGET_FILE:klimt>")
  # Decomposed mesh colliders are cached inside the build folder, not in the user's ~/.cache.
  set(env "KLIMT_CACHE_DIR=${CMAKE_BINARY_DIR}/test-cache")
  if(KT_TIMEOUT)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${KT_TIMEOUT} ENVIRONMENT "${env}")
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "${env}")
  endif()
endfunction()

klimt_test(unit_tests
  unit/chain_test.cpp
  unit/model_test.cpp
  unit/kinematics_test.cpp
  unit/yaml_test.cpp
  unit/urdf_test.cpp
  unit/assets_test.cpp
  unit/robustness_test.cpp
  unit/jacobian_test.cpp
  unit/ik_test.cpp
  unit/profiles_test.cpp
  unit/trajectory_test.cpp
  unit/dynamics_test.cpp
  unit/floating_base_test.cpp
  unit/checks_test.cpp
  unit/reader_errors_test.cpp
  # CAD models (issue 12): small VRML files written by the tests
  unit/cad_unit_test.cpp
)
target_link_libraries(unit_tests PRIVATE ZLIB::ZLIB)  # cad_unit_test writes a gzip'd VRML file
# The Bullet simulation against closed-form answers (physical validation).
klimt_test(sim_tests unit/sim_test.cpp unit/joint_dynamics_test.cpp unit/floating_sim_test.cpp unit/collision_query_test.cpp)
target_link_libraries(sim_tests PRIVATE klimt::sim)
# Mesh colliders of convex pieces (issue 11): decomposition, a ball in a cup, the cache, the switch.
klimt_test(decompose_tests unit/decompose_test.cpp)
target_link_libraries(decompose_tests PRIVATE klimt::sim klimt::run)
if(EXISTS ${KLIMT_SHARED_ROBOTS}/README.md)
  klimt_test(conformance_tests conformance/robots_test.cpp conformance/library_conformance_test.cpp)
  # The CAD models of ../shared/cad (issue 12), beside ../shared/robots; the loop simulates.
  klimt_test(cad_tests conformance/cad_test.cpp)
  target_link_libraries(cad_tests PRIVATE klimt::sim)
  target_compile_definitions(cad_tests PRIVATE KLIMT_SHARED_CAD="${KLIMT_SHARED_ROBOTS}/../cad")
  # The dynamics against an independent peer, Orocos KDL (installed by scripts/install-deps.sh).
  if(NOT KLIMT_HAVE_KDL)
    message(FATAL_ERROR "The tests need Orocos KDL and kdl_parser: apt-get install liborocos-kdl-dev libkdl-parser-dev")
  endif()
  # And the simulator's dynamics open loop against klimt's, and klimt's mass matrix against KDL's.
  klimt_test(kdl_tests conformance/kdl_dynamics_test.cpp conformance/sim_dynamics_test.cpp)
  target_include_directories(kdl_tests SYSTEM PRIVATE ${KDL_PARSER_INCLUDE_DIR} ${KLIMT_TINYXML2_INCLUDE_DIR})
  target_link_libraries(kdl_tests PRIVATE klimt::sim PkgConfig::OROCOS_KDL ${KDL_PARSER_LIBRARY})
else()
  # Not skipped: without the real robots the test run fails and says why.
  message(WARNING "No shared robots at ${KLIMT_SHARED_ROBOTS}: the conformance tests will fail "
                  "(set -DKLIMT_SHARED_ROBOTS=DIR or the environment variable KLIMT_SHARED_ROBOTS)")
  add_test(NAME conformance_shared_robots_missing
           COMMAND sh -c "echo 'error: no shared robots at ${KLIMT_SHARED_ROBOTS}'; exit 1")
endif()
klimt_test(integration_tests integration/cli_test.cpp)

# Counts malloc calls; the sanitizers replace malloc themselves, so not in that build.
if(NOT KLIMT_SANITIZE)
  klimt_test(alloc_tests unit/no_alloc_test.cpp)
  target_link_libraries(alloc_tests PRIVATE klimt::sim)
endif()

# Offscreen rendering: the frame description (no GL), and pictures and videos (OSMesa; the videos
# are read back with libavformat). Reference images: tests/data/render, see render_image_test.cpp.
# Like klimt_test, with the test names prefixed by "render." (ctest -R render).
add_executable(render_tests unit/render_frame_test.cpp unit/render_image_test.cpp)
target_compile_options(render_tests PRIVATE ${KLIMT_WARNINGS})
target_include_directories(render_tests PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(render_tests PRIVATE klimt::render PkgConfig::KLIMT_LIBAV GTest::gtest GTest::gtest_main)
target_compile_definitions(render_tests PRIVATE
  KLIMT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  KLIMT_SHARED_ROBOTS="${KLIMT_SHARED_ROBOTS}")
gtest_discover_tests(render_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "render.")

# Scene runs (issue 7): the scene reader, assembly and planning, and `klimt run` end to end on
# every shipped scene at low resolution; the MP4 is read back with libavformat.
pkg_check_modules(KLIMT_TEST_LIBAV REQUIRED IMPORTED_TARGET libavformat libavcodec libavutil)
klimt_test(run_tests unit/scene_test.cpp unit/scene_errors_test.cpp unit/stages_test.cpp integration/run_test.cpp)
target_link_libraries(run_tests PRIVATE klimt::run PkgConfig::KLIMT_TEST_LIBAV)
# The CLI test of `klimt render` reads the pictures back.
target_link_libraries(integration_tests PRIVATE klimt::render)

# The library of real robots and grippers (issue 19): the catalogue loads, plans, renders, its
# reach is the datasheets', the delta's loops close; `klimt library` on the command line.
klimt_test(library_tests unit/library_test.cpp)
target_link_libraries(library_tests PRIVATE klimt::run klimt::render)

# Dynamic response testing (issue 13): closed forms of the response library, and `klimt response`.
klimt_test(response_tests unit/response_test.cpp integration/response_cli_test.cpp)
target_link_libraries(response_tests PRIVATE klimt::run)

# The installed package (issue 15): cmake --install into a temporary prefix, examples/cpp built
# against it with find_package(klimt) and run, the public headers only, pkg-config klimt.
add_test(NAME package_install_consumer
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/package/install_consumer.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR}
                 ${CMAKE_INSTALL_LIBDIR} ${CMAKE_SOURCE_DIR}/assets/robots/industrial6.yaml)
set_tests_properties(package_install_consumer PROPERTIES TIMEOUT 300)

# The Python module (python/): pytest over tests/python, against the CLI and the shared robots.
if(KLIMT_BUILD_PYTHON)
  add_test(NAME python_tests COMMAND ${KLIMT_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_SOURCE_DIR}/tests/python)
  set_tests_properties(python_tests PROPERTIES TIMEOUT 900 ENVIRONMENT
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python;KLIMT_CLI=$<TARGET_FILE:klimt>;KLIMT_SHARED_ROBOTS=${KLIMT_SHARED_ROBOTS};PYTHONDONTWRITEBYTECODE=1")
endif()

# Sweeps (issue 14): the sweep file, `klimt sweep` and `klimt compare` end to end (worker
# counts, mpirun -n 2 where klimt has MPI, failures, crashes, --resume after kill -9, Ctrl-C).
klimt_test(sweep_tests integration/sweep_test.cpp)
target_link_libraries(sweep_tests PRIVATE klimt_sweep)
if(KLIMT_HAVE_MPI)
  target_compile_definitions(sweep_tests PRIVATE KLIMT_TEST_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()
# report.html in headless Chromium (Debian's chromium, over the DevTools pipe): no console
# errors, one table row per variant, a screenshot that is not blank; a run's page too.
add_test(NAME sweep_report_browser
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/sweep/browser_test.sh $<TARGET_FILE:klimt> ${CMAKE_SOURCE_DIR})
set_tests_properties(sweep_report_browser PROPERTIES TIMEOUT 300)

# Key frames and replay.glb of a run (issue 14): replay.glb through Khronos' glTF-Validator
# (npm gltf-validator, pinned in web/package.json, installed by scripts/install-deps.sh),
# key frames that are not blank, trajectory.csv unchanged by either.
add_test(NAME replay_gltf_validator
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/replay/replay_test.sh $<TARGET_FILE:klimt> ${CMAKE_SOURCE_DIR})
set_tests_properties(replay_gltf_validator PROPERTIES TIMEOUT 120)

# Reliability (issue 17): the regression inputs of the fuzz targets (tests/fuzz/regressions/),
# replayed through the same entry points the libFuzzer programs of scripts/fuzz.sh run.
klimt_test(fuzz_replay_tests unit/fuzz_replay_test.cpp ${CMAKE_SOURCE_DIR}/tests/fuzz/targets.cpp)
target_include_directories(fuzz_replay_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests)
target_link_libraries(fuzz_replay_tests PRIVATE klimt::run klimt::render klimt_sweep)
# And end to end (tests/integration/reliability_test.cpp): reproducible runs with any number of
# rendering threads, interrupts, --timeout and --max-memory, a full disk (tmpfs where it can be
# mounted, else the writer's hook), read-only output, twenty short runs under a watchdog.
# (gtest_discover_tests fills no variable with the names, so the timeout goes with the discovery.)
klimt_test(reliability_tests TIMEOUT 600 integration/reliability_test.cpp)

# The gRPC server `klimt serve` and its C++ and Python clients (issue 16): tests/server/.
if(KLIMT_HAVE_SERVER)
  add_subdirectory(server)
endif()
