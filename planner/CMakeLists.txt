# G-code → natural cubic spline → constant-feed, jerk-limited timing → inverse kinematics, as a
# transport-free library. The planner process (DDS publisher of the trajectory chunks) is added
# with the DDS layer, on top of hil::planner::TrajectoryStream.
file(GLOB HIL_PLANNER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(hil_planner ${HIL_PLANNER_SOURCES})
target_include_directories(hil_planner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hil_planner PUBLIC hil_robots Eigen3::Eigen spdlog::spdlog)
target_compile_options(hil_planner PRIVATE ${HIL_WARNINGS})
# Shipped sample programs (planner/programs/*.gcode).
target_compile_definitions(hil_planner PUBLIC HIL_PLANNER_PROGRAMS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/programs")
