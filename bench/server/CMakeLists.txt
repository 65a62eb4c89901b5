# klimt serve over the wire (issue 16): bench_server (C++ client) and bench_client.py (Python).
add_executable(bench_server bench_server.cpp)
target_compile_options(bench_server PRIVATE ${KLIMT_WARNINGS})
target_link_libraries(bench_server PRIVATE klimt_client klimt::sim klimt::render)
target_compile_definitions(bench_server PRIVATE KLIMT_SOURCE_DIR="${CMAKE_SOURCE_DIR}" KLIMT_CLI="$<TARGET_FILE:klimt>")
add_dependencies(bench_server klimt)
