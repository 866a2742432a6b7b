# Supervisor component tests.
# The milling library belongs to supervisor/CMakeLists.txt; until it defines it, build it here.
if(NOT TARGET hil_milling)
  add_library(hil_milling ${CMAKE_SOURCE_DIR}/supervisor/src/milling.cpp)
  target_include_directories(hil_milling PUBLIC ${CMAKE_SOURCE_DIR}/supervisor/include)
  target_link_libraries(hil_milling PUBLIC Eigen3::Eigen)
  target_compile_options(hil_milling PRIVATE ${HIL_WARNINGS})
endif()

hil_add_gtest(test_milling SOURCES test_milling.cpp LIBS hil_milling LABELS unit)
hil_add_gtest(test_milling_no_alloc SOURCES test_milling_no_alloc.cpp LIBS hil_milling LABELS unit)

hil_add_gtest(test_scenario SOURCES test_scenario.cpp LIBS hil_supervisor_core LABELS unit)
hil_add_gtest(test_metrics SOURCES test_metrics.cpp LIBS hil_supervisor_core LABELS unit)
hil_add_gtest(test_run_registry SOURCES test_run_registry.cpp LIBS hil_supervisor_core LABELS unit)

if(HIL_WITH_DDS)
  # End to end through the launcher: real processes, real DDS on loopback.
  hil_add_gtest(test_hil_run SOURCES test_hil_run.cpp LIBS hil_subprocess nlohmann_json::nlohmann_json
                LABELS "supervisor;integration")
  target_compile_definitions(test_hil_run PRIVATE HIL_LAUNCH="$<TARGET_FILE:hil-launch>"
                             HIL_CONTROLLER="$<TARGET_FILE:hil-controller>"
                             HIL_TEST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  add_dependencies(test_hil_run hil-launch hil-supervisor)
  foreach(t hil-plant hil-controller hil-planner)
    if(TARGET ${t})
      add_dependencies(test_hil_run ${t})
    endif()
  endforeach()
endif()
