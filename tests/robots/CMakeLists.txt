# One test executable per file, so each robot's tests build on their own.
file(GLOB HIL_ROBOT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${HIL_ROBOT_TESTS})
  get_filename_component(name ${src} NAME_WE)
  hil_add_gtest(${name} SOURCES ${src} LIBS hil_robots LABELS unit)
endforeach()
