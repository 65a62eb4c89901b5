# The gRPC server and its clients (issue 16): every call against the in-process result, many
# clients at once, lockstep, a killed client, refused requests, memory over 1,000 cycles. Each
# suite starts its own `klimt serve` on a free loopback port. ctest -R Server
klimt_test(server_tests server_test.cpp)
target_link_libraries(server_tests PRIVATE klimt_client klimt::sim klimt::render klimt::run)
target_compile_definitions(server_tests PRIVATE KLIMT_STEPPING_CLIENT="$<TARGET_FILE:server_stepping_client>")
add_executable(server_stepping_client stepping_client.cpp)
target_compile_options(server_stepping_client PRIVATE ${KLIMT_WARNINGS})
target_link_libraries(server_stepping_client PRIVATE klimt_client)
add_dependencies(server_tests server_stepping_client klimt)

# The Python client klimt.client (pytest; starts its own server too).
if(KLIMT_HAVE_PYTHON_CLIENT)
  add_test(NAME server_python_tests
           COMMAND ${KLIMT_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test_client.py)
  set_tests_properties(server_python_tests PROPERTIES TIMEOUT 120 ENVIRONMENT
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python;KLIMT_CLI=$<TARGET_FILE:klimt>;PYTHONDONTWRITEBYTECODE=1")
endif()
