# Planner tests. The shared programs live in ../shared/programs beside the checkout (also in CI).
set(HIL_SHARED_PROGRAMS_DIR ${CMAKE_SOURCE_DIR}/../shared/programs)

hil_add_gtest(test_planner_gcode SOURCES test_gcode.cpp LIBS hil_planner LABELS unit planner)
target_compile_definitions(test_planner_gcode PRIVATE HIL_SHARED_PROGRAMS_DIR="${HIL_SHARED_PROGRAMS_DIR}")

hil_add_gtest(test_planner_plan SOURCES test_plan.cpp LIBS hil_planner LABELS unit planner)
target_compile_definitions(test_planner_plan PRIVATE HIL_SHARED_PROGRAMS_DIR="${HIL_SHARED_PROGRAMS_DIR}")

hil_add_gtest(test_planner_trajectory SOURCES test_trajectory.cpp LIBS hil_planner LABELS unit planner)
