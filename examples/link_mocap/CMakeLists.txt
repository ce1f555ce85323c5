# A tiny outside project: finds the installed libmocap package and links mocap::mocap.
cmake_minimum_required(VERSION 3.22)
project(link_mocap LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(mocap 0.1 REQUIRED)
add_executable(link_mocap main.cc)
target_link_libraries(link_mocap PRIVATE mocap::mocap)
