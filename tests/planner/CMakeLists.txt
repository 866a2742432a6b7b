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

# Fuzz target for the reader and planner. libFuzzer needs clang (deploy/debian-packages.txt lists
# clang-14 and libclang-rt-14-dev); it is built here with its own compiler call because the project
# compiler may be GCC. The ctest entry runs it for 10 s over a corpus seeded with the shipped and
# the shared programs. Without clang, the same target replays the seed corpus once.
set(HIL_PLANNER_FUZZ_SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_gcode.cpp
    ${CMAKE_SOURCE_DIR}/planner/src/gcode.cpp
    ${CMAKE_SOURCE_DIR}/planner/src/plan.cpp
    ${CMAKE_SOURCE_DIR}/planner/src/scurve.cpp
    ${CMAKE_SOURCE_DIR}/planner/src/spline.cpp)
set(HIL_PLANNER_FUZZ_CORPUS ${CMAKE_CURRENT_BINARY_DIR}/fuzz_gcode_corpus)
file(MAKE_DIRECTORY ${HIL_PLANNER_FUZZ_CORPUS})
find_program(HIL_CLANGXX NAMES clang++-14 clang++)
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  add_executable(fuzz_gcode ${HIL_PLANNER_FUZZ_SOURCES})
  target_include_directories(fuzz_gcode PRIVATE ${CMAKE_SOURCE_DIR}/planner/include)
  target_link_libraries(fuzz_gcode PRIVATE Eigen3::Eigen)
  target_compile_options(fuzz_gcode PRIVATE -fsanitize=fuzzer,address,undefined ${HIL_WARNINGS})
  target_link_options(fuzz_gcode PRIVATE -fsanitize=fuzzer,address,undefined)
  set(HIL_PLANNER_FUZZ_EXE $<TARGET_FILE:fuzz_gcode>)
  set(HIL_PLANNER_LIBFUZZER ON)
elseif(HIL_CLANGXX)
  get_target_property(HIL_EIGEN_INCLUDE Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
  set(HIL_PLANNER_FUZZ_EXE ${CMAKE_CURRENT_BINARY_DIR}/libfuzzer_gcode)
  add_custom_command(
    OUTPUT ${HIL_PLANNER_FUZZ_EXE}
    COMMAND ${HIL_CLANGXX} -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined
            -I${CMAKE_SOURCE_DIR}/planner/include -isystem ${HIL_EIGEN_INCLUDE}
            ${HIL_PLANNER_FUZZ_SOURCES} -o ${HIL_PLANNER_FUZZ_EXE}
    DEPENDS ${HIL_PLANNER_FUZZ_SOURCES}
    COMMENT "Building the libFuzzer target fuzz_gcode with ${HIL_CLANGXX}"
    VERBATIM)
  add_custom_target(fuzz_gcode ALL DEPENDS ${HIL_PLANNER_FUZZ_EXE})
  set(HIL_PLANNER_LIBFUZZER ON)
else()
  add_executable(fuzz_gcode ${HIL_PLANNER_FUZZ_SOURCES} fuzz_replay_main.cpp)
  target_include_directories(fuzz_gcode PRIVATE ${CMAKE_SOURCE_DIR}/planner/include)
  target_link_libraries(fuzz_gcode PRIVATE Eigen3::Eigen)
  set(HIL_PLANNER_FUZZ_EXE $<TARGET_FILE:fuzz_gcode>)
  set(HIL_PLANNER_LIBFUZZER OFF)
endif()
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
