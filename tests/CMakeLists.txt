include(GoogleTest)

# hil_add_gtest(NAME SOURCES... LIBS libs... [LABELS labels...])
function(hil_add_gtest name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main GTest::gmock)
  target_compile_options(${name} PRIVATE ${HIL_WARNINGS})
  # gtest_discover_tests writes the LABELS value unquoted, so a list would split into extra
  # properties: join the labels into one ("dds_integration"); ctest -L takes a regex, so
  # -L dds and -L integration both select it.
  string(REPLACE ";" "_" labels "${ARG_LABELS}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${labels}")
endfunction()

foreach(piece dds robots plant controller planner supervisor deploy)
  if(NOT HIL_WITH_DDS AND piece STREQUAL "dds")
    continue()
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${piece}/CMakeLists.txt)
    add_subdirectory(${piece})
  endif()
endforeach()
