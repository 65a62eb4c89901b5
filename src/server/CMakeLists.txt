# The gRPC server (issue 16): `klimt serve`, the C++ client klimt::Client (include/klimt/client.hpp)
# and the generated code of proto/klimt/v1/klimt.proto. Optional: without gRPC (Debian
# libgrpc++-dev, protobuf-compiler-grpc) klimt builds without them and says so.
option(KLIMT_WITH_SERVER "Build klimt serve and its clients when gRPC is found" ON)
if(NOT KLIMT_WITH_SERVER)
  message(STATUS "klimt serve: off (KLIMT_WITH_SERVER=OFF)")
  set(KLIMT_HAVE_SERVER OFF PARENT_SCOPE)
  return()
endif()
pkg_check_modules(KLIMT_GRPC IMPORTED_TARGET grpc++>=1.30 protobuf)
find_program(KLIMT_PROTOC protoc)
find_program(KLIMT_GRPC_CPP_PLUGIN grpc_cpp_plugin)
if(NOT KLIMT_GRPC_FOUND OR NOT KLIMT_PROTOC OR NOT KLIMT_GRPC_CPP_PLUGIN)
  message(STATUS "klimt serve: without the gRPC server and clients (apt-get install libgrpc++-dev "
                 "protobuf-compiler-grpc; scripts/install-deps.sh does)")
  set(KLIMT_HAVE_SERVER OFF PARENT_SCOPE)
  return()
endif()
message(STATUS "klimt serve: gRPC ${KLIMT_GRPC_grpc++_VERSION}, protobuf ${KLIMT_GRPC_protobuf_VERSION}")
set(KLIMT_HAVE_SERVER ON PARENT_SCOPE)

set(_proto_dir ${CMAKE_SOURCE_DIR}/proto)
set(_proto ${_proto_dir}/klimt/v1/klimt.proto)
set(_gen ${CMAKE_BINARY_DIR}/proto)
set(_gen_files ${_gen}/klimt/v1/klimt.pb.cc ${_gen}/klimt/v1/klimt.pb.h
               ${_gen}/klimt/v1/klimt.grpc.pb.cc ${_gen}/klimt/v1/klimt.grpc.pb.h)
add_custom_command(OUTPUT ${_gen_files}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_gen}
  COMMAND ${KLIMT_PROTOC} -I ${_proto_dir} --cpp_out=${_gen} --grpc_out=${_gen}
          --plugin=protoc-gen-grpc=${KLIMT_GRPC_CPP_PLUGIN} ${_proto}
  DEPENDS ${_proto}
  COMMENT "protoc: klimt/v1/klimt.proto (C++)")

# The generated messages and stubs; generated code, so without the project's -Werror.
add_library(klimt_proto STATIC ${_gen}/klimt/v1/klimt.pb.cc ${_gen}/klimt/v1/klimt.grpc.pb.cc)
target_include_directories(klimt_proto PUBLIC $<BUILD_INTERFACE:${_gen}>)
target_link_libraries(klimt_proto PUBLIC PkgConfig::KLIMT_GRPC)
set_target_properties(klimt_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The service: state (models, worlds, sessions), the calls, the render thread.
add_library(klimt_server STATIC service.cpp service_worlds.cpp service_runs.cpp registry.cpp convert.cpp server.cpp)
target_include_directories(klimt_server PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_compile_options(klimt_server PRIVATE ${KLIMT_WARNINGS})
find_package(PNG REQUIRED)
target_link_libraries(klimt_server PUBLIC klimt::core PRIVATE klimt_proto klimt::sim klimt::render klimt::run
                      PNG::PNG Threads::Threads)
add_library(klimt::server ALIAS klimt_server)

# The C++ client (include/klimt/client.hpp).
add_library(klimt_client STATIC client.cpp)
target_include_directories(klimt_client PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_compile_options(klimt_client PRIVATE ${KLIMT_WARNINGS})
target_link_libraries(klimt_client PUBLIC klimt::core klimt::render PRIVATE klimt_proto Threads::Threads)
add_library(klimt::client ALIAS klimt_client)

# `klimt serve`
target_sources(klimt PRIVATE ${CMAKE_SOURCE_DIR}/src/cli/cmd_serve.cpp)
target_link_libraries(klimt PRIVATE klimt_server)
target_compile_definitions(klimt PRIVATE KLIMT_HAVE_SERVER)
