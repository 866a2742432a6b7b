# A controller of one's own, built outside the bench's tree against the installed package:
#   cmake --install /path/to/bench/build --prefix $HOME/hil        (once, from the bench)
#   cmake -S . -B build -G Ninja -DCMAKE_PREFIX_PATH=$HOME/hil && cmake --build build
cmake_minimum_required(VERSION 3.20)
project(own_controller LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

# hil::dds brings its headers, Eigen, spdlog, CLI11 and both DDS vendors.
find_package(hil 0.1 REQUIRED)

add_executable(own-controller own_controller.cpp)
target_link_libraries(own-controller PRIVATE hil::dds)
target_compile_options(own-controller PRIVATE -Wall -Wextra -Wpedantic)
