# Tracks a sequence with the installed libmocap package (docs/architecture.md).
cmake_minimum_required(VERSION 3.22)
project(track_sequence LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(mocap 0.1 REQUIRED)
add_executable(track_sequence main.cc)
target_link_libraries(track_sequence PRIVATE mocap::mocap)
