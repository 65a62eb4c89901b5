# The Python module `klimt` (pybind11 + numpy): build/python/klimt/ is an importable package
# (PYTHONPATH=build/python), holding the compiled extension _klimt, __init__.py and the stubs.
# Debian's Python: configure with -DPython3_EXECUTABLE=/usr/bin/python3 (scripts/build.sh does).
find_package(Python3 3.9 COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.10 CONFIG)
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(FATAL_ERROR "The Python module needs Python 3 with its headers and pybind11 (Debian: apt-get install "
                      "python3-dev pybind11-dev python3-numpy; scripts/install-deps.sh does), found Python3: "
                      "'${Python3_EXECUTABLE}', pybind11: '${pybind11_DIR}'. Or configure with -DKLIMT_BUILD_PYTHON=OFF.")
endif()
# The interpreter of the tests (tests/CMakeLists.txt: python_tests).
set(KLIMT_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} CACHE INTERNAL "")

# The extension is a shared object: the static klimt libraries it links need position-independent code.
set_target_properties(klimt_core klimt_sim klimt_render klimt_run PROPERTIES POSITION_INDEPENDENT_CODE ON)

# One file per area, so that a change rebuilds one (pybind11 code compiles slowly).
pybind11_add_module(klimt_python MODULE
  src/module.cpp
  src/model.cpp
  src/dynamics.cpp
  src/sim.cpp
  src/render.cpp
)
target_include_directories(klimt_python PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_options(klimt_python PRIVATE ${KLIMT_WARNINGS})
target_link_libraries(klimt_python PRIVATE klimt::core klimt::sim klimt::render klimt::run yaml-cpp)
set(KLIMT_PYTHON_PACKAGE_DIR ${CMAKE_BINARY_DIR}/python/klimt)
set_target_properties(klimt_python PROPERTIES
  OUTPUT_NAME _klimt
  LIBRARY_OUTPUT_DIRECTORY ${KLIMT_PYTHON_PACKAGE_DIR})

# The pure-Python part of the package, copied beside the extension whenever it changes
# (`ninja klimt_python` brings both up to date).
set(KLIMT_PYTHON_FILES __init__.py __init__.pyi py.typed)
set(_klimt_python_copies)
foreach(f ${KLIMT_PYTHON_FILES})
  add_custom_command(OUTPUT ${KLIMT_PYTHON_PACKAGE_DIR}/${f}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/klimt/${f} ${KLIMT_PYTHON_PACKAGE_DIR}/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/klimt/${f})
  list(APPEND _klimt_python_copies ${KLIMT_PYTHON_PACKAGE_DIR}/${f})
endforeach()
add_custom_target(klimt_python_files ALL DEPENDS ${_klimt_python_copies})
add_dependencies(klimt_python klimt_python_files)

# cmake --install: into the interpreter's platform site directory under the install prefix,
# lib/python3.X/dist-packages on Debian (Debian's sysconfig writes its /usr/local scheme as
# local/lib/...; the prefix already holds that part). pip (pyproject.toml, scikit-build-core)
# sets KLIMT_PYTHON_INSTALL_DIR to its wheel's root instead.
if(NOT DEFINED KLIMT_PYTHON_INSTALL_DIR)
  execute_process(
    COMMAND ${Python3_EXECUTABLE} -c
      "import sysconfig; p = sysconfig.get_path('platlib', vars={'platbase': '', 'base': ''}).lstrip('/'); print(p[6:] if p.startswith('local/') else p)"
    OUTPUT_VARIABLE _klimt_platlib OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(KLIMT_PYTHON_INSTALL_DIR ${_klimt_platlib} CACHE STRING "Where cmake --install puts the klimt package (relative to the prefix)")
endif()
install(TARGETS klimt_python LIBRARY DESTINATION ${KLIMT_PYTHON_INSTALL_DIR}/klimt COMPONENT python)
foreach(f ${KLIMT_PYTHON_FILES})
  install(FILES klimt/${f} DESTINATION ${KLIMT_PYTHON_INSTALL_DIR}/klimt COMPONENT python)
endforeach()

# The gRPC client klimt.client (issue 16): client.py beside the extension, and the messages and
# stubs of proto/klimt/v1/klimt.proto generated into build/python/klimt/v1/ (Debian
# python3-grpcio, python3-protobuf; grpc_python_plugin from protobuf-compiler-grpc).
find_program(KLIMT_GRPC_PYTHON_PLUGIN grpc_python_plugin)
if(KLIMT_HAVE_SERVER AND KLIMT_GRPC_PYTHON_PLUGIN)
  set(_py_gen ${CMAKE_BINARY_DIR}/python/klimt/v1)
  add_custom_command(OUTPUT ${_py_gen}/klimt_pb2.py ${_py_gen}/klimt_pb2_grpc.py ${_py_gen}/__init__.py
    COMMAND ${CMAKE_COMMAND} -E make_directory ${_py_gen}
    COMMAND ${KLIMT_PROTOC} -I ${CMAKE_SOURCE_DIR}/proto --python_out=${CMAKE_BINARY_DIR}/python
            --grpc_out=${CMAKE_BINARY_DIR}/python --plugin=protoc-gen-grpc=${KLIMT_GRPC_PYTHON_PLUGIN}
            ${CMAKE_SOURCE_DIR}/proto/klimt/v1/klimt.proto
    COMMAND ${CMAKE_COMMAND} -E touch ${_py_gen}/__init__.py
    DEPENDS ${CMAKE_SOURCE_DIR}/proto/klimt/v1/klimt.proto
    COMMENT "protoc: klimt/v1/klimt.proto (Python)")
  add_custom_command(OUTPUT ${KLIMT_PYTHON_PACKAGE_DIR}/client.py
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/klimt/client.py ${KLIMT_PYTHON_PACKAGE_DIR}/client.py
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/klimt/client.py)
  add_custom_target(klimt_python_client ALL
    DEPENDS ${_py_gen}/klimt_pb2.py ${_py_gen}/klimt_pb2_grpc.py ${KLIMT_PYTHON_PACKAGE_DIR}/client.py)
  add_dependencies(klimt_python klimt_python_client)
  install(FILES klimt/client.py DESTINATION ${KLIMT_PYTHON_INSTALL_DIR}/klimt COMPONENT python)
  install(FILES ${_py_gen}/__init__.py ${_py_gen}/klimt_pb2.py ${_py_gen}/klimt_pb2_grpc.py
          DESTINATION ${KLIMT_PYTHON_INSTALL_DIR}/klimt/v1 COMPONENT python)
  set(KLIMT_HAVE_PYTHON_CLIENT ON CACHE INTERNAL "")
else()
  set(KLIMT_HAVE_PYTHON_CLIENT OFF CACHE INTERNAL "")
endif()
