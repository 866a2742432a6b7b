# G-code → natural cubic spline → constant-feed, jerk-limited timing → inverse kinematics, as a
# transport-free library, and the planner process hil-planner (DDS publisher of the trajectory
# chunks, planner_main.cpp + planner_node.cpp) on top of hil::planner::TrajectoryStream.
file(GLOB HIL_PLANNER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# The process sources stay out of the transport-free library.
list(FILTER HIL_PLANNER_SOURCES EXCLUDE REGEX "/planner_(main|node)\\.cpp$")
add_library(hil_planner ${HIL_PLANNER_SOURCES})
target_include_directories(hil_planner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hil_planner PUBLIC hil_robots hil_wire Eigen3::Eigen spdlog::spdlog)
target_compile_options(hil_planner PRIVATE ${HIL_WARNINGS})
# Shipped sample programs (planner/programs/*.gcode).
target_compile_definitions(hil_planner PUBLIC HIL_PLANNER_PROGRAMS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/programs")

# The planner process: publishes the trajectory chunks a horizon ahead of the plant.
if(HIL_WITH_DDS)
  add_executable(hil-planner src/planner_main.cpp src/planner_node.cpp)
  target_link_libraries(hil-planner PRIVATE hil_planner hil_dds CLI11::CLI11 spdlog::spdlog)
  target_compile_options(hil-planner PRIVATE ${HIL_WARNINGS})
endif()
