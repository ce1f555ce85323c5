# A user's own energy term plugged into the installed libmocap's tracker (docs/energy.md,
# "Terms of your own").
cmake_minimum_required(VERSION 3.22)
project(custom_term LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(mocap 0.1 REQUIRED)
add_executable(custom_term main.cc)
target_link_libraries(custom_term PRIVATE mocap::mocap)
