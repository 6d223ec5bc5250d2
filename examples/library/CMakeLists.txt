# A program of your own on orbitrace's library: build against an installed orbitrace with
#   cmake -S examples/library -B build-example -DCMAKE_PREFIX_PATH=<orbitrace's install prefix>
#   cmake --build build-example
cmake_minimum_required(VERSION 3.25)
project(orbitrace_library_example LANGUAGES CXX)

find_package(orbitrace CONFIG REQUIRED)

add_executable(render_three_frames render_three_frames.cpp)
target_link_libraries(render_three_frames PRIVATE orbitrace::orbitrace)
