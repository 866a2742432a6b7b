# Planner tests. The shared programs live in ../shared/programs beside the checkout (also in CI).
set(HIL_SHARED_PROGRAMS_DIR ${CMAKE_SOURCE_DIR}/../shared/programs)
# A clone without it: the tests that read it skip (tests/support/shared_programs.hpp), the fuzz
# corpus goes without it.
set(HIL_SHARED_CORPUS)
if(EXISTS ${HIL_SHARED_PROGRAMS_DIR})
  set(HIL_SHARED_CORPUS ${HIL_SHARED_PROGRAMS_DIR})
else()
  message(STATUS "No ${HIL_SHARED_PROGRAMS_DIR}: the tests of the shared programs will skip")
endif()

hil_add_gtest(test_planner_gcode SOURCES test_gcode.cpp LIBS hil_planner LABELS unit planner)
target_compile_definitions(test_planner_gcode PRIVATE HIL_SHARED_PROGRAMS_DIR="${HIL_SHARED_PROGRAMS_DIR}")
target_include_directories(test_planner_gcode PRIVATE ${CMAKE_SOURCE_DIR}/tests/support)

hil_add_gtest(test_planner_plan SOURCES test_plan.cpp LIBS hil_planner LABELS unit planner)
target_compile_definitions(test_planner_plan PRIVATE HIL_SHARED_PROGRAMS_DIR="${HIL_SHARED_PROGRAMS_DIR}")
target_include_directories(test_planner_plan PRIVATE ${CMAKE_SOURCE_DIR}/tests/support)

hil_add_gtest(test_planner_trajectory SOURCES test_trajectory.cpp LIBS hil_planner LABELS unit planner)

# Fuzz target for the reader, the planner and the robot mapping (the IKM stream). libFuzzer needs
# clang (deploy/debian-packages.txt lists clang-14 and libclang-rt-14-dev); see
# tests/support/libfuzzer.cmake. The ctest entry runs it for 10 s over a corpus seeded with the
# shipped and the shared programs. Without clang, the same target replays the seed corpus once.
set(HIL_PLANNER_FUZZ_SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_gcode.cpp
    ${CMAKE_SOURCE_DIR}/planner/src/gcode.cpp
    ${CMAKE_SOURCE_DIR}/planner/src/plan.cpp
    ${CMAKE_SOURCE_DIR}/planner/src/scurve.cpp
    ${CMAKE_SOURCE_DIR}/planner/src/spline.cpp
    ${CMAKE_SOURCE_DIR}/planner/src/trajectory_stream.cpp
    ${HIL_ROBOTS_FUZZ_SOURCES})
set(HIL_PLANNER_FUZZ_CORPUS ${CMAKE_CURRENT_BINARY_DIR}/fuzz_gcode_corpus)
file(MAKE_DIRECTORY ${HIL_PLANNER_FUZZ_CORPUS})
include(${CMAKE_SOURCE_DIR}/tests/support/libfuzzer.cmake)
hil_fuzz_target(fuzz_gcode SOURCES ${HIL_PLANNER_FUZZ_SOURCES}
                INCLUDES ${CMAKE_SOURCE_DIR}/planner/include ${HIL_ROBOTS_FUZZ_INCLUDES}
                DEFINES HIL_ROBOTS_DIR="${CMAKE_SOURCE_DIR}/robots"
                LIBS yaml-cpp spdlog::spdlog LINK -lyaml-cpp -lfmt)
set(HIL_PLANNER_FUZZ_EXE ${fuzz_gcode_EXE})
set(HIL_PLANNER_LIBFUZZER ${fuzz_gcode_LIBFUZZER})
if(HIL_PLANNER_LIBFUZZER)
  # -timeout is per input and catches a hang, not a slow plan: a 949-byte mutant of
  # spider4-free-motion.gcode plans in 1.8 s on this instrumented build (60 times its seed, in the
  # spline's refinement against the path tolerance) and passed 5 s under a loaded ctest -j2.
  add_test(NAME planner_fuzz_gcode
           COMMAND ${HIL_PLANNER_FUZZ_EXE} -max_total_time=10 -timeout=30 -rss_limit_mb=2048 -print_final_stats=1
                   ${HIL_PLANNER_FUZZ_CORPUS} ${CMAKE_SOURCE_DIR}/planner/programs ${HIL_SHARED_CORPUS})
else()
  add_test(NAME planner_fuzz_gcode
           COMMAND ${HIL_PLANNER_FUZZ_EXE} ${CMAKE_SOURCE_DIR}/planner/programs ${HIL_SHARED_CORPUS})
endif()
set_tests_properties(planner_fuzz_gcode PROPERTIES LABELS "fuzz;planner" TIMEOUT 120)

# Planning time for a generated 10,000-line program (not a ctest test: run it by hand).
add_executable(bench_planner bench_planner.cpp)
target_link_libraries(bench_planner PRIVATE hil_planner benchmark::benchmark)
target_compile_options(bench_planner PRIVATE ${HIL_WARNINGS})

# The planner process across vendors: chunks against the core stream, late joiner, streaming
# bound, refusals (domains 2-9).
if(TARGET hil-planner)
  hil_add_gtest(test_planner_node SOURCES test_planner_node.cpp LIBS hil_planner hil_dds hil_subprocess
                LABELS planner dds integration)
  target_compile_definitions(test_planner_node PRIVATE HIL_PLANNER_EXE="$<TARGET_FILE:hil-planner>")
  add_dependencies(test_planner_node hil-planner)
endif()
