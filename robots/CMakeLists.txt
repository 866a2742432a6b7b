# Kinematics and dynamics of ARROW and SPIDER4: plain components with no DDS, shared by
# plant, controller and planner.
file(GLOB HIL_ROBOTS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(hil_robots ${HIL_ROBOTS_SOURCES})
target_include_directories(hil_robots PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hil_robots PUBLIC Eigen3::Eigen PRIVATE hil_yaml)
target_compile_options(hil_robots PRIVATE ${HIL_WARNINGS})
# Where the shipped parameter files live (robots/<name>/<name>.yaml); overridable at run time
# with HIL_ROBOTS_DIR.
target_compile_definitions(hil_robots PRIVATE HIL_ROBOTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
# What a fuzz target compiles, instrumented, to have the robot models (tests/*/CMakeLists.txt):
# their sources and the YAML reader's, and their include folders.
set(HIL_ROBOTS_FUZZ_SOURCES ${HIL_ROBOTS_SOURCES} ${CMAKE_SOURCE_DIR}/yaml/src/strict.cpp CACHE INTERNAL "")
set(HIL_ROBOTS_FUZZ_INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_SOURCE_DIR}/yaml/include CACHE INTERNAL "")
