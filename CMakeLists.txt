cmake_minimum_required(VERSION 3.25)
project(klimt VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()


option(KLIMT_BUILD_TESTS "Build the tests" ON)
option(KLIMT_BUILD_BENCH "Build the benchmarks" ON)
option(KLIMT_SANITIZE "Build with -fsanitize=address,undefined" OFF)
# The fuzz build (scripts/fuzz.sh, clang): only the readers and the libFuzzer targets of tests/fuzz,
# instrumented for coverage and under ASan/UBSan; no simulator, renderer, CLI or tests.
option(KLIMT_FUZZ "Build only the readers and the libFuzzer targets (clang)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(urdfdom REQUIRED CONFIG)
find_package(CLI11 REQUIRED CONFIG)
find_package(nlohmann_json 3.10 REQUIRED CONFIG)
# The pkg-config prefixes are KLIMT_*: the installed package creates the same imported targets
# again in its users' projects (cmake/klimtConfig.cmake.in), where a plain PkgConfig::BULLET could
# meet the user's own (float) Bullet.
pkg_check_modules(KLIMT_MUPARSER REQUIRED IMPORTED_TARGET muparser)
pkg_check_modules(KLIMT_TINYXML REQUIRED IMPORTED_TARGET tinyxml)
# Meshes: assimp's formats, and VRML / Inventor scene graphs through Coin3D (Debian libcoin-dev);
# zlib inflates gzip-compressed VRML.
find_package(assimp 5.2 REQUIRED CONFIG)
find_package(Coin REQUIRED CONFIG)
find_package(ZLIB REQUIRED)
include(GNUInstallDirs)

# Project code: warnings are errors. Applied per target so that third-party code is not affected.
set(KLIMT_WARNINGS -Wall -Wextra -Werror)
if(KLIMT_FUZZ)
  # clang warns where GCC does not; the fuzz build must not stop on a warning the normal build
  # (GCC, -Werror) does not see.
  set(KLIMT_WARNINGS -Wall -Wextra)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
if(KLIMT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# klimt::core — chain, model, kinematics, io
add_library(klimt_core
  src/chain/error.cpp
  src/chain/attribute.cpp
  src/chain/chain.cpp
  src/chain/classify.cpp
  src/chain/mount.cpp
  src/model/compile.cpp
  src/model/coupling.cpp
  src/model/checks.cpp
  src/kinematics/fk.cpp
  src/kinematics/jacobian.cpp
  src/kinematics/configuration.cpp
  src/kinematics/ik.cpp
  src/io/resources.cpp
  src/io/yaml_robot_read.cpp
  src/io/yaml_robot_write.cpp
  src/io/urdf_read.cpp
  src/io/urdf_write.cpp
  src/io/load.cpp
  src/io/mesh_guard.cpp
  # The one mesh loader (assimp and Coin3D) of the renderer, the colliders and mass properties.
  src/io/mesh_file.cpp
  # CAD models (issue 12): VRML97 / VRML 1.0 / Inventor through Coin3D, the robot formats on them.
  src/cad/scene.cpp
  src/cad/openhrp.cpp
  src/cad/xml_robots.cpp
  src/cad/import.cpp
  src/dynamics/dynamics.cpp
  src/trajectory/profiles.cpp
  src/trajectory/plan.cpp
  src/trajectory/resolve.cpp
  src/io/program_yaml.cpp
  src/io/yaml_util.cpp
  # The library of real robots and grippers (issue 19): include/klimt/library.hpp.
  src/library/catalogue.cpp
  src/library/workspace.cpp
)
add_library(klimt::core ALIAS klimt_core)
# The catalogue (assets/library): the installed one relative to the executable (bin/../share/klimt,
# so that a moved install still finds it), else the source tree's.
file(RELATIVE_PATH KLIMT_INSTALLED_LIBRARY ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_DATADIR}/klimt/assets/library)
set_property(SOURCE src/library/catalogue.cpp APPEND PROPERTY COMPILE_DEFINITIONS
             KLIMT_INSTALLED_LIBRARY="${KLIMT_INSTALLED_LIBRARY}" KLIMT_SOURCE_LIBRARY="${CMAKE_SOURCE_DIR}/assets/library")
# The hot loops (fk, jacobian, ik, sincos, dynamics) are written for the vectorizer, which GCC 12 runs
# fully only at -O3 (project-wide -O3 trips GCC 12's false -Wrestrict warnings in std::string).
if(NOT CMAKE_BUILD_TYPE STREQUAL "Debug")
  set_source_files_properties(src/kinematics/fk.cpp src/kinematics/jacobian.cpp src/kinematics/ik.cpp
                              src/dynamics/dynamics.cpp
                              PROPERTIES COMPILE_OPTIONS "-O3")
endif()
target_include_directories(klimt_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                             $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
                                      PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# The public headers are C++20: users of the package get the standard with the target.
target_compile_features(klimt_core PUBLIC cxx_std_20)
target_compile_options(klimt_core PRIVATE ${KLIMT_WARNINGS})
target_link_libraries(klimt_core PUBLIC Eigen3::Eigen
  PRIVATE yaml-cpp urdfdom::urdfdom_model PkgConfig::KLIMT_MUPARSER PkgConfig::KLIMT_TINYXML
          assimp::assimp Coin::Coin ZLIB::ZLIB)

if(KLIMT_FUZZ)
  add_subdirectory(tests/fuzz)
  return()
endif()

# klimt::sim — Bullet multibodies (double precision: bullet-float64.pc defines
# BT_USE_DOUBLE_PRECISION; a plain find_package(Bullet) would silently pick the float build).
pkg_check_modules(KLIMT_BULLET REQUIRED IMPORTED_TARGET bullet-float64)
add_library(klimt_sim
  src/sim/shapes.cpp
  src/sim/collision_query.cpp
  src/sim/kept_pairs.cpp
  src/sim/decompose.cpp
  src/sim/constraints.cpp
  src/sim/world.cpp
  src/sim/world_step.cpp
  src/sim/controller.cpp
  src/sim/simulation.cpp
)
add_library(klimt::sim ALIAS klimt_sim)
target_include_directories(klimt_sim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_options(klimt_sim PRIVATE ${KLIMT_WARNINGS})
# Convex decomposition of concave mesh colliders: HACD from Bullet's extras (Debian
# libbullet-extras-dev ships the library without a .pc file; its Real is double in either build).
# Large meshes are simplified for it first by meshoptimizer (as the renderer's levels of detail).
find_library(KLIMT_HACD_LIBRARY NAMES HACD-float64 REQUIRED)
find_package(meshoptimizer REQUIRED CONFIG)
target_link_libraries(klimt_sim PUBLIC klimt::core PRIVATE PkgConfig::KLIMT_BULLET ${KLIMT_HACD_LIBRARY}
                      meshoptimizer::meshoptimizer)

# klimt::render — offscreen rendering (OSMesa, assimp, libpng, libav*), see render/CMakeLists.txt
add_subdirectory(render)

# The command-line tool: build/klimt
add_executable(klimt
  src/cli/main.cpp
  src/cli/common.cpp
  src/cli/cmd_info.cpp
  src/cli/cmd_check.cpp
  src/cli/cmd_fk.cpp
  src/cli/cmd_convert.cpp
  src/cli/cmd_import.cpp
  src/cli/cmd_mount.cpp
  src/cli/cmd_ik.cpp
  src/cli/cmd_plan.cpp
  src/cli/cmd_render.cpp
  src/cli/cmd_simulate.cpp
)
target_include_directories(klimt PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_options(klimt PRIVATE ${KLIMT_WARNINGS})
target_link_libraries(klimt PRIVATE klimt::core klimt::sim klimt::render CLI11::CLI11 nlohmann_json::nlohmann_json)
set_target_properties(klimt PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# ---- klimt::run — scene runs (issue 7): scene files, assembly, planning, the simulated and
# rendered run, report.json, trajectory.csv and plots (PLplot's pngcairo device). `klimt run`.
pkg_check_modules(KLIMT_PLPLOT REQUIRED IMPORTED_TARGET plplot)
find_package(Threads REQUIRED)
add_library(klimt_run
  src/io/scene_yaml.cpp
  src/run/assemble.cpp
  src/run/plan_scene.cpp
  src/run/plan_check.cpp
  # klimt check of robots and scenes (issue 17): meshes, mass properties, couplings, plans.
  src/run/check.cpp
  src/run/options.cpp
  src/run/simulation.cpp
  src/run/output_folder.cpp
  src/run/frame_pipeline.cpp
  src/run/pictures.cpp
  src/run/record.cpp
  src/run/outputs.cpp
  src/run/run.cpp
  src/run/metrics.cpp
  src/run/report.cpp
  src/run/plots.cpp
  src/run/replay.cpp
  # The glTF 2.0 binary writer of replay.glb (src/gltf/glb.hpp).
  src/gltf/glb.cpp
  # report.html of a run; the sweep's page is drawn by the same code (src/sweep/html.cpp).
  src/sweep/html.cpp
  # Dynamic response testing (issue 13): `klimt response`, include/klimt/response.hpp.
  src/response/excitation.cpp
  src/response/time_domain.cpp
  src/response/frequency.cpp
  src/response/linearize.cpp
  src/response/experiment.cpp
  src/response/scene.cpp
  src/response/report.cpp
  src/response/plots.cpp
  # The library's pictures, contact sheet and workspace plot (library.hpp).
  src/library/sheet.cpp
)
add_library(klimt::run ALIAS klimt_run)
target_include_directories(klimt_run PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_options(klimt_run PRIVATE ${KLIMT_WARNINGS})
target_link_libraries(klimt_run PUBLIC klimt::core klimt::sim
  PRIVATE klimt::render yaml-cpp PkgConfig::KLIMT_PLPLOT Threads::Threads
          # header-only: not needed to link the installed static library
          $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
target_sources(klimt PRIVATE src/cli/cmd_run.cpp src/cli/cmd_response.cpp src/cli/cmd_library.cpp)
target_link_libraries(klimt PRIVATE klimt::run)
target_compile_definitions(klimt PRIVATE KLIMT_DEFAULT_SCENE="${CMAKE_SOURCE_DIR}/scenes/demo.yaml")
# The installed CLI finds the installed scenes relative to its own executable (bin/../share/klimt),
# so that an installed tree still works after it is moved. Only cmd_run.cpp reads it.
file(RELATIVE_PATH KLIMT_INSTALLED_SCENES ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_DATADIR}/klimt/scenes)
set_property(SOURCE src/cli/cmd_run.cpp APPEND PROPERTY COMPILE_DEFINITIONS KLIMT_INSTALLED_SCENES="${KLIMT_INSTALLED_SCENES}")
# ---- end of klimt::run

# ---- klimt_sweep — sweeps and comparisons (issue 14): sweep files, variants, worker processes,
# MPI distribution (optional), results.csv/json; report.html is drawn in klimt_run (html.cpp).
# `klimt sweep`, `klimt compare`.
add_library(klimt_sweep
  src/sweep/path.cpp
  src/sweep/read.cpp
  src/sweep/build.cpp
  src/sweep/results.cpp
  src/sweep/runner.cpp
  src/sweep/mpi.cpp
  src/sweep/check.cpp
)
target_include_directories(klimt_sweep PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_options(klimt_sweep PRIVATE ${KLIMT_WARNINGS})
target_link_libraries(klimt_sweep PUBLIC klimt::run PRIVATE yaml-cpp $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
# Open MPI from Debian (libopenmpi-dev, openmpi-bin); without it the sweep runs on one machine.
option(KLIMT_WITH_MPI "Spread sweeps over MPI ranks when MPI is found" ON)
if(KLIMT_WITH_MPI)
  find_package(MPI COMPONENTS CXX)
endif()
if(KLIMT_WITH_MPI AND MPI_CXX_FOUND)
  target_link_libraries(klimt_sweep PRIVATE MPI::MPI_CXX)
  target_compile_definitions(klimt_sweep PRIVATE KLIMT_HAVE_MPI)
  set(KLIMT_HAVE_MPI ON)
  message(STATUS "klimt sweep: MPI ${MPI_CXX_VERSION} (mpirun: ${MPIEXEC_EXECUTABLE})")
else()
  set(KLIMT_HAVE_MPI OFF)
  message(STATUS "klimt sweep: without MPI (apt-get install libopenmpi-dev openmpi-bin)")
endif()
# The 3D viewer of the sweep's replays (@google/model-viewer, pinned in web/package.json,
# installed by scripts/install-deps.sh with npm ci into web/node_modules, not committed): its
# classic-script bundle is copied into the build (and installed to share/klimt/web); the sweep
# copies it beside report.html. Without it the page links the replays and says how to get it.
set(KLIMT_VIEWER_SOURCE ${CMAKE_SOURCE_DIR}/web/node_modules/@google/model-viewer/dist/model-viewer-umd.min.js)
set(KLIMT_VIEWER_JS ${CMAKE_BINARY_DIR}/web/model-viewer.min.js)
if(EXISTS ${KLIMT_VIEWER_SOURCE})
  configure_file(${KLIMT_VIEWER_SOURCE} ${KLIMT_VIEWER_JS} COPYONLY)
  install(FILES ${KLIMT_VIEWER_JS} DESTINATION ${CMAKE_INSTALL_DATADIR}/klimt/web)
  file(RELATIVE_PATH _klimt_viewer_rel ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_DATADIR}/klimt/web/model-viewer.min.js)
  set_property(SOURCE src/sweep/runner.cpp APPEND PROPERTY COMPILE_DEFINITIONS
               KLIMT_VIEWER_JS_BUILD="${KLIMT_VIEWER_JS}" KLIMT_VIEWER_JS_INSTALLED="${_klimt_viewer_rel}")
  message(STATUS "klimt sweep: 3D viewer ${KLIMT_VIEWER_SOURCE}")
else()
  message(STATUS "klimt sweep: no 3D viewer (scripts/install-deps.sh runs npm ci in web/)")
endif()
target_sources(klimt PRIVATE src/cli/cmd_sweep.cpp)
target_link_libraries(klimt PRIVATE klimt_sweep)
add_library(klimt::sweep ALIAS klimt_sweep)

# Orocos KDL, the peer of the benchmarks and of the dynamics cross-check (Debian:
# liborocos-kdl-dev, libkdl-parser-dev).
# kdl_parser is found by plain paths: its CMake config (find_package(kdl_parser CONFIG)) pulls in
# urdf -> pluginlib -> ament_cmake, which stops the whole configure with a hard error when the
# ament_package Python module is missing, and `pkg-config kdl_parser` fails for want of pluginlib.pc.
# Linking needs only libkdl_parser and orocos-kdl (the shared library brings its own dependencies:
# urdf, rosconsole, tinyxml, tinyxml2); its header includes <tinyxml.h>, <tinyxml2.h> and
# <urdf_model/model.h>. The limits are read with urdfdom (already a dependency of klimt).
pkg_check_modules(OROCOS_KDL IMPORTED_TARGET orocos-kdl)
find_path(KDL_PARSER_INCLUDE_DIR kdl_parser/kdl_parser.hpp)
find_library(KDL_PARSER_LIBRARY kdl_parser)
find_path(KLIMT_TINYXML2_INCLUDE_DIR tinyxml2.h)
if(OROCOS_KDL_FOUND AND KDL_PARSER_INCLUDE_DIR AND KDL_PARSER_LIBRARY AND KLIMT_TINYXML2_INCLUDE_DIR)
  set(KLIMT_HAVE_KDL ON)
endif()

# The real robots (test data, never copied into the project) live beside the checkout.
get_filename_component(_klimt_robots_default ${CMAKE_SOURCE_DIR}/../shared/robots ABSOLUTE)
set(KLIMT_SHARED_ROBOTS ${_klimt_robots_default} CACHE PATH "Folder of the shared real robots (../shared/robots)")

# klimt::klimt — everything (core, sim, render, run) for users of the package.
add_library(klimt_all INTERFACE)
add_library(klimt::klimt ALIAS klimt_all)
target_link_libraries(klimt_all INTERFACE klimt::core klimt::sim klimt::render klimt::run klimt_sweep)

# cmake --install: libraries, public headers, the CLI, scenes and assets, CMake package, klimt.pc
include(cmake/install.cmake)

# The gRPC server `klimt serve` and the C++ client (issue 16): src/server/CMakeLists.txt; optional,
# KLIMT_HAVE_SERVER says whether gRPC was found.
add_subdirectory(src/server)

# The Python module (pybind11, numpy): python/CMakeLists.txt, tests in tests/python.
option(KLIMT_BUILD_PYTHON "Build the Python module klimt (needs python3-dev, pybind11-dev, python3-numpy)" ON)
if(KLIMT_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(KLIMT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(KLIMT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
