# Plant simulator tests: one executable per file. The benchmark is built but not run by ctest.
file(GLOB HIL_PLANT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${HIL_PLANT_TESTS})
  get_filename_component(name ${src} NAME_WE)
  hil_add_gtest(${name} SOURCES ${src} LIBS hil_plant_sim hil_robots spdlog::spdlog LABELS unit)
endforeach()

add_executable(bench_plant bench_plant.cpp)
target_link_libraries(bench_plant PRIVATE hil_plant_sim hil_robots benchmark::benchmark)
target_compile_options(bench_plant PRIVATE ${HIL_WARNINGS})
