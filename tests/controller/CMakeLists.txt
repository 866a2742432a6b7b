# One test executable per file (the allocation counter replaces operator new for its own
# executable only). The benchmark is built but not registered with ctest.
file(GLOB HIL_CONTROLLER_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
# test_node_*: the controller process over DDS (below).
list(FILTER HIL_CONTROLLER_TESTS EXCLUDE REGEX "/test_node_[^/]*\\.cpp$")
foreach(src ${HIL_CONTROLLER_TESTS})
  get_filename_component(name ${src} NAME_WE)
  set(test_target controller_${name})
  set(libs hil_control_laws)
  if(name MATCHES "^test_closed_loop")
    # In-process closed loops need the plant simulator.
    if(NOT TARGET hil_plant_sim)
      continue()
    endif()
    list(APPEND libs hil_plant_sim)
  endif()
  hil_add_gtest(${test_target} SOURCES ${src} LIBS ${libs} LABELS unit controller)
  target_include_directories(${test_target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endforeach()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench_control_step.cpp)
  add_executable(controller_benchmark bench_control_step.cpp)
  target_link_libraries(controller_benchmark PRIVATE hil_control_laws benchmark::benchmark)
  target_compile_options(controller_benchmark PRIVATE ${HIL_WARNINGS})
endif()

# The controller process: its per-sample path in-process on DDS, and real processes (plant,
# planner, controllers) in lockstep, live swaps and the real-time options. Each test uses its
# own DDS domains in 80-99.
if(HIL_WITH_DDS AND TARGET hil_controller_node)
  hil_add_gtest(controller_test_node_no_alloc SOURCES test_node_no_alloc.cpp LIBS hil_controller_node
                LABELS "controller;dds;integration")
  hil_add_gtest(controller_test_node_reference_buffer SOURCES test_node_reference_buffer.cpp LIBS hil_controller_node
                LABELS "controller;unit")
  hil_add_gtest(controller_test_node_control_loop SOURCES test_node_control_loop.cpp LIBS hil_controller_node
                LABELS "controller;unit")

  set(process_tests)
  foreach(name test_node_lockstep test_node_swap test_node_realtime_options)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp AND TARGET hil-plant AND TARGET hil-planner)
      hil_add_gtest(controller_${name} SOURCES ${name}.cpp
                    LIBS hil_controller_node hil_plant_node hil_plant_sim hil_subprocess
                    LABELS "controller;dds;integration;process")
      target_include_directories(controller_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
      target_compile_definitions(controller_${name} PRIVATE
        HIL_CONTROLLER_BINARY="$<TARGET_FILE:hil-controller>"
        HIL_PLANT_BINARY="$<TARGET_FILE:hil-plant>"
        HIL_PLANNER_BINARY="$<TARGET_FILE:hil-planner>"
        HIL_CONTROLLER_TEST_PROGRAMS="${CMAKE_CURRENT_SOURCE_DIR}/programs")
      add_dependencies(controller_${name} hil-controller hil-plant hil-planner)
    endif()
  endforeach()
endif()
