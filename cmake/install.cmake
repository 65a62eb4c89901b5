# Installation (issue 15). `cmake --install build --prefix P` gives
#   P/bin/klimt                                   the command line
#   P/lib/libklimt_{core,sim,render,run,sweep}.a        the libraries (static)
#   P/include/klimt/*.hpp                         the public headers only (src/ and render/ keep theirs)
#   P/share/klimt/{scenes,assets}                 the shipped scenes and the robots they use
#   P/lib/cmake/klimt/                            find_package(klimt): klimt::core, ::sim, ::render, ::run, ::klimt
#   P/lib/pkgconfig/klimt.pc                      pkg-config --cflags --libs klimt
# The libraries are static, so their private dependencies travel with them as link-only
# dependencies: klimtConfig.cmake finds them again, klimt.pc lists them.
include(CMakePackageConfigHelpers)

set_target_properties(klimt_core PROPERTIES EXPORT_NAME core)
set_target_properties(klimt_sim PROPERTIES EXPORT_NAME sim)
set_target_properties(klimt_render PROPERTIES EXPORT_NAME render)
set_target_properties(klimt_run PROPERTIES EXPORT_NAME run)
set_target_properties(klimt_sweep PROPERTIES EXPORT_NAME sweep)
set_target_properties(klimt_all PROPERTIES EXPORT_NAME klimt)

install(TARGETS klimt_core klimt_sim klimt_render klimt_run klimt_sweep klimt_all EXPORT klimtTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS klimt RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/klimt DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp")
# Side by side as in the source tree: the scenes refer to ../assets/... The installed `klimt run`
# without a scene runs share/klimt/scenes/demo.yaml (see KLIMT_INSTALLED_SCENES, src/cli/cmd_run.cpp).
install(DIRECTORY scenes assets DESTINATION ${CMAKE_INSTALL_DATADIR}/klimt)

set(KLIMT_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/klimt)
install(EXPORT klimtTargets NAMESPACE klimt:: DESTINATION ${KLIMT_CMAKE_DIR})
configure_package_config_file(cmake/klimtConfig.cmake.in ${PROJECT_BINARY_DIR}/klimtConfig.cmake
                              INSTALL_DESTINATION ${KLIMT_CMAKE_DIR})
# 0.x: a new minor version may change the API.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/klimtConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/klimtConfig.cmake ${PROJECT_BINARY_DIR}/klimtConfigVersion.cmake
        DESTINATION ${KLIMT_CMAKE_DIR})

# klimt.pc finds its prefix from its own place (${pcfiledir}), so that an installed tree can move.
file(RELATIVE_PATH KLIMT_PC_PREFIX ${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig ${CMAKE_INSTALL_PREFIX})
string(REGEX REPLACE "/$" "" KLIMT_PC_PREFIX "${KLIMT_PC_PREFIX}")
# klimt_sweep's MPI (when it was built with it), for pkg-config users.
set(KLIMT_PC_MPI "")
if(KLIMT_HAVE_MPI)
  set(KLIMT_PC_MPI " ompi")
endif()
configure_file(cmake/klimt.pc.in ${PROJECT_BINARY_DIR}/klimt.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/klimt.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
