cmake_minimum_required(VERSION 3.22)
project(mocap VERSION 0.1.0 LANGUAGES CXX)

# Release by default: the tools and benchmarks are judged by their speed.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG" CACHE STRING "" FORCE)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(MOCAP_BUILD_TESTS "Build the unit and end-to-end tests" ON)
option(MOCAP_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(MOCAP_BUILD_APPS "Build the command-line tools" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

include(GNUInstallDirs)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(MocapDependencies)
include(MocapHelpers)

if(MOCAP_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(libmocap)
if(MOCAP_BUILD_APPS)
  add_subdirectory(apps)
endif()
if(MOCAP_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(MOCAP_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

include(MocapPackage)
