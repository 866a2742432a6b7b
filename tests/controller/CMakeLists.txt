# One test executable per file (the allocation counter replaces operator new for its own
# executable only). The benchmark is built but not registered with ctest.
file(GLOB HIL_CONTROLLER_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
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
