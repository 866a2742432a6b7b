# Plant simulator tests: one executable per file. The benchmarks are built but not run by ctest.
file(GLOB HIL_PLANT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_plant_*.cpp)
list(FILTER HIL_PLANT_TESTS EXCLUDE REGEX "test_plant_(process_|wrench_schedule|command_arbiter|loop_|machine_options)")
foreach(src ${HIL_PLANT_TESTS})
  get_filename_component(name ${src} NAME_WE)
  hil_add_gtest(${name} SOURCES ${src} LIBS hil_plant_sim hil_robots spdlog::spdlog LABELS unit)
endforeach()

# The plant's step as both the process and the batch run it (plant/src/plant_loop.hpp).
hil_add_gtest(test_plant_loop_no_alloc SOURCES test_plant_loop_no_alloc.cpp LIBS hil_plant_loop LABELS unit)

add_executable(bench_plant bench_plant.cpp)
target_link_libraries(bench_plant PRIVATE hil_plant_sim hil_robots benchmark::benchmark)
target_compile_options(bench_plant PRIVATE ${HIL_WARNINGS})

if(HIL_WITH_DDS)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_plant_wrench_schedule.cpp)
    hil_add_gtest(test_plant_wrench_schedule SOURCES test_plant_wrench_schedule.cpp LIBS hil_plant_node LABELS unit)
  endif()
  hil_add_gtest(test_plant_command_arbiter SOURCES test_plant_command_arbiter.cpp LIBS hil_plant_node LABELS unit)
  hil_add_gtest(test_plant_machine_options SOURCES test_plant_machine_options.cpp LIBS hil_plant_node LABELS unit)

  # The plant process over real DDS: each test in its own domain (60-79), so ctest -j is safe.
  foreach(name test_plant_process_lockstep test_plant_process_safety test_plant_process_modes)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp)
      hil_add_gtest(${name} SOURCES ${name}.cpp LIBS hil_plant_node hil_subprocess LABELS "plant;dds;integration")
      target_compile_definitions(${name} PRIVATE HIL_PLANT_BINARY="$<TARGET_FILE:hil-plant>")
      add_dependencies(${name} hil-plant)
    endif()
  endforeach()

  # Real-time late accounting against the real controller with --delay-answer (domains 71-72).
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_plant_process_known_delay.cpp AND TARGET hil-controller)
    hil_add_gtest(test_plant_process_known_delay SOURCES test_plant_process_known_delay.cpp
                  LIBS hil_plant_node hil_subprocess LABELS "plant;dds;integration;process"
                  SERIAL "*Realtime*")  # on SCHED_FIFO: alone
    target_compile_definitions(test_plant_process_known_delay PRIVATE HIL_PLANT_BINARY="$<TARGET_FILE:hil-plant>"
                               HIL_CONTROLLER_BINARY="$<TARGET_FILE:hil-controller>")
    add_dependencies(test_plant_process_known_delay hil-plant hil-controller)
  endif()

  # Real-time factor of the plant process in lockstep with a constant command (not a test).
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench_plant_process.cpp)
  add_executable(bench_plant_process bench_plant_process.cpp)
  target_link_libraries(bench_plant_process PRIVATE hil_plant_node hil_subprocess CLI11::CLI11 GTest::gtest)
  target_compile_options(bench_plant_process PRIVATE ${HIL_WARNINGS})
  target_include_directories(bench_plant_process PRIVATE ${CMAKE_SOURCE_DIR}/tests/support)
  target_compile_definitions(bench_plant_process PRIVATE HIL_PLANT_BINARY="$<TARGET_FILE:hil-plant>")
  add_dependencies(bench_plant_process hil-plant)
  endif()
endif()
