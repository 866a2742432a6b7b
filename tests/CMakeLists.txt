include(GoogleTest)

# DDS domains of the tests, one per test so that ctest -j is safe, all at most 101: a domain's
# well-known ports (7400 + 250 d + ...) then stay below Linux's ephemeral range (32768-60999).
# Inside it, another process's ephemeral socket can sit on a port a participant would have used;
# the participant moves on, but its peers' discovery still goes to the old port, and Fast DDS 2.9
# does not check the domain id of what it discovers: runs of different domains were seen mixing.
#   dds 10-37, planner 2-9, e2e (supervisor) 50-58, the real-time bench test 59, plant 60-79,
#   controller 80-94, deploy 95-101, the live view's browser test 1;
#   42 is the bench's default, never used by a test.

# hil_add_gtest(NAME SOURCES... LIBS libs... [LABELS labels...] [SERIAL gtest-filter])
# SERIAL: the tests the filter selects run alone (RUN_SERIAL). For real-time runs on SCHED_FIFO:
# beside other tests they starve them (a lockstep plant test beside the known-delay test had a
# step time out) and are disturbed by their network traffic (a SPIDER4 standby run beside a
# lockstep e2e run lost its plant to a safe stop), as measured in a fresh-clone CI run.
function(hil_add_gtest name)
  cmake_parse_arguments(ARG "" "SERIAL" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main GTest::gmock)
  # What several tests share (process harness, vendor pairs, run records, malloc limiter).
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests/support)
  target_compile_options(${name} PRIVATE ${HIL_WARNINGS})
  # gtest_discover_tests writes the LABELS value unquoted, so a list would split into extra
  # properties: join the labels into one ("dds_integration"); ctest -L takes a regex, so
  # -L dds and -L integration both select it.
  string(REPLACE ";" "_" labels "${ARG_LABELS}")
  if(ARG_SERIAL)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "-${ARG_SERIAL}" PROPERTIES LABELS "${labels}")
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "${ARG_SERIAL}"
                         PROPERTIES LABELS "${labels}" RUN_SERIAL TRUE)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${labels}")
  endif()
endfunction()

foreach(piece dds yaml robots plant controller planner supervisor deploy fuzz stress)
  if(NOT HIL_WITH_DDS AND piece STREQUAL "dds")
    continue()
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${piece}/CMakeLists.txt)
    add_subdirectory(${piece})
  endif()
endforeach()

# The no-allocation tests count at malloc (tests/support/malloc_limiter.hpp). An OBJECT library,
# so that its malloc, calloc and realloc are part of each executable and interpose glibc's.
add_library(hil_malloc_limiter OBJECT support/malloc_limiter.cpp)
target_include_directories(hil_malloc_limiter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_options(hil_malloc_limiter PRIVATE ${HIL_WARNINGS})
foreach(t test_arrow_no_alloc test_plant_no_alloc test_plant_loop_no_alloc controller_test_no_allocation
          controller_test_node_no_alloc test_milling_no_alloc)
  if(TARGET ${t})
    target_link_libraries(${t} PRIVATE hil_malloc_limiter)
  endif()
endforeach()
