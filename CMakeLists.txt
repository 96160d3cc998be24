cmake_minimum_required(VERSION 3.22)
# Debian's VTK (pulled in by PCL) needs the C language enabled.
project(percept VERSION 0.1.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

option(PERCEPT_BUILD_TESTS "Build the tests" ON)
option(PERCEPT_WERROR "Treat warnings in percept's own code as errors" ON)

find_package(Threads REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(absl CONFIG REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PCL 1.12 REQUIRED COMPONENTS common io kdtree search features filters segmentation sample_consensus registration)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(spdlog CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_library(DLIB_LIBRARY dlib REQUIRED)
# Ray casting of core/sim (Debian 12 ships Embree 3; target `embree`).
find_package(embree 3 CONFIG REQUIRED)

# Warnings for our own targets only (third-party headers come in as SYSTEM).
add_library(percept_warnings INTERFACE)
target_compile_options(percept_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-unused-parameter)
if(PERCEPT_WERROR)
  target_compile_options(percept_warnings INTERFACE -Werror)
endif()

set(PERCEPT_SOURCE_ROOT ${CMAKE_CURRENT_SOURCE_DIR})
set(PERCEPT_SHARED_DATA ${CMAKE_CURRENT_SOURCE_DIR}/../shared/data CACHE PATH
    "Real datasets used by tests and evaluation (skipped when absent)")

add_subdirectory(proto)
add_subdirectory(core)
add_subdirectory(server)
add_subdirectory(clients)
if(PERCEPT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
