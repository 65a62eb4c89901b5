# A program that uses the installed klimt package. Build it against an install prefix P:
#   cmake -S examples/cpp -B build-example -G Ninja -DCMAKE_PREFIX_PATH=P
#   cmake --build build-example
#   build-example/klimt-example assets/robots/industrial6.yaml
cmake_minimum_required(VERSION 3.25)
project(klimt_example LANGUAGES CXX)

find_package(klimt CONFIG REQUIRED)

add_executable(klimt-example main.cpp)
# klimt::klimt brings everything: headers, the static libraries and their dependencies, C++20.
target_link_libraries(klimt-example PRIVATE klimt::klimt)
