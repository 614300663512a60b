# Builds calibrate_example.cc against an installed abical:
#   cmake -S docs/examples -B build-example -DCMAKE_PREFIX_PATH=$HOME/.local
cmake_minimum_required(VERSION 3.16)
project(calibrate_example LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(abical REQUIRED)
add_executable(calibrate_example calibrate_example.cc)
target_link_libraries(calibrate_example PRIVATE abical::abical)
