cmake_minimum_required(VERSION 3.20)
# C is needed because idlc emits C sources for Cyclone DDS.
project(hil_bench VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

# Warnings for our own code only; generated vendor code is compiled without them (see idl/).
set(HIL_WARNINGS -Wall -Wextra -Wpedantic)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(SQLite3 REQUIRED)  # the run record (supervisor/RECORD.md)
# OFF builds only the transport-free components (models, laws, planner) and their tests.
option(HIL_WITH_DDS "Build the DDS layer and the processes" ON)
if(HIL_WITH_DDS)
  find_package(fastcdr REQUIRED)
  find_package(fastrtps REQUIRED)
  find_package(CycloneDDS REQUIRED)
endif()
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(Threads REQUIRED)

enable_testing()
# Install layout of `cmake --install` (the package config for find_package(hil) is in dds/).
include(GNUInstallDirs)

# The wire types alone (dds/include/hil/dds/wire.hpp, header-only): what the transport-free cores
# (plant loop, run recorder, batch runner) exchange, with or without a DDS vendor.
add_library(hil_wire INTERFACE)
target_include_directories(hil_wire INTERFACE ${CMAKE_SOURCE_DIR}/dds/include)
target_link_libraries(hil_wire INTERFACE Eigen3::Eigen)

if(HIL_WITH_DDS)
  add_subdirectory(idl)
  add_subdirectory(deploy)
  add_subdirectory(dds)
endif()
add_subdirectory(yaml)
add_subdirectory(robots)
add_subdirectory(plant)
add_subdirectory(controller)
add_subdirectory(planner)
add_subdirectory(supervisor)
add_subdirectory(tests)
