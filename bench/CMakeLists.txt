find_package(benchmark REQUIRED)
add_executable(bench_fk bench_fk.cpp)
target_compile_options(bench_fk PRIVATE ${KLIMT_WARNINGS})
target_link_libraries(bench_fk PRIVATE klimt::core benchmark::benchmark)
target_compile_definitions(bench_fk PRIVATE KLIMT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  KLIMT_SHARED_ROBOTS="${KLIMT_SHARED_ROBOTS}")
