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
hil_add_gtest(test_paper_comparison SOURCES test_paper_comparison.cpp LIBS hil_run_core nlohmann_json::nlohmann_json LABELS unit)
hil_add_gtest(test_run_recorder SOURCES test_run_recorder.cpp LIBS hil_run_core nlohmann_json::nlohmann_json LABELS unit)
target_compile_definitions(test_run_recorder PRIVATE HIL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
hil_add_gtest(test_topic_record SOURCES test_topic_record.cpp LIBS hil_run_core SQLite::SQLite3 LABELS unit)
if(TARGET hil_run_tools)
  hil_add_gtest(test_security_folder SOURCES test_security_folder.cpp LIBS hil_run_tools hil_subprocess LABELS supervisor)
endif()

if(HIL_WITH_DDS)
  # End to end through the launcher: real processes, real DDS on loopback.
  # The real-time runs (SCHED_FIFO where granted) run alone.
  hil_add_gtest(test_hil_run SOURCES test_hil_run.cpp LIBS hil_subprocess hil_planner hil_run_core nlohmann_json::nlohmann_json
                LABELS "supervisor;integration" SERIAL "*RealTime*")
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

if(HIL_WITH_DDS)
  # The fault matrix: SIGKILL and SIGSTOP of every process of a run, in lockstep and in real time,
  # and a stranger writing what no process may on the run's topics.
  add_executable(hil_test_stranger stranger.cpp)
  target_link_libraries(hil_test_stranger PRIVATE hil_dds hil_robots CLI11::CLI11 nlohmann_json::nlohmann_json)
  target_compile_options(hil_test_stranger PRIVATE ${HIL_WARNINGS})
  hil_add_gtest(test_fault_matrix SOURCES test_fault_matrix.cpp LIBS hil_subprocess hil_run_core nlohmann_json::nlohmann_json
                LABELS "supervisor;integration")
  target_compile_definitions(test_fault_matrix PRIVATE HIL_LAUNCH="$<TARGET_FILE:hil-launch>"
                             HIL_BATCH="$<TARGET_FILE:hil-batch>" HIL_STRANGER="$<TARGET_FILE:hil_test_stranger>"
                             HIL_TEST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  add_dependencies(test_fault_matrix hil-launch hil-batch hil-supervisor hil-plant hil-controller hil-planner
                   hil_test_stranger)
endif()

if(HIL_WITH_DDS)
  # `hil batch` / hil-batch against `hil run` of the same scenarios (real processes, real DDS).
  hil_add_gtest(test_batch SOURCES test_batch.cpp LIBS hil_subprocess hil_run_core nlohmann_json::nlohmann_json
                LABELS "supervisor;integration")
  target_compile_definitions(test_batch PRIVATE HIL_LAUNCH="$<TARGET_FILE:hil-launch>"
                             HIL_BATCH="$<TARGET_FILE:hil-batch>"
                             HIL_TEST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
                             HIL_PROJECT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_dependencies(test_batch hil-launch hil-batch hil-supervisor hil-plant hil-controller hil-planner)
endif()

if(HIL_WITH_DDS)
  # Bring your own controller: installs this build into a temporary prefix, builds
  # controller/examples/own-controller out of tree against it with the same generator and compiler,
  # and runs it in a lockstep run (a free domain from the launcher). Not hil_add_gtest: it needs a
  # TIMEOUT (install + build + a 16 s simulated run).
  add_executable(test_own_controller test_own_controller.cpp)
  target_link_libraries(test_own_controller PRIVATE hil_subprocess nlohmann_json::nlohmann_json GTest::gtest_main)
  target_compile_options(test_own_controller PRIVATE ${HIL_WARNINGS})
  target_compile_definitions(test_own_controller PRIVATE
    HIL_LAUNCH="$<TARGET_FILE:hil-launch>"
    HIL_CMAKE="${CMAKE_COMMAND}"
    HIL_CMAKE_GENERATOR="${CMAKE_GENERATOR}"
    HIL_CMAKE_MAKE_PROGRAM="${CMAKE_MAKE_PROGRAM}"
    HIL_CXX_COMPILER="${CMAKE_CXX_COMPILER}"
    HIL_BUILD_DIR="${CMAKE_BINARY_DIR}"
    HIL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    HIL_EXAMPLE_DIR="${CMAKE_SOURCE_DIR}/controller/examples/own-controller"
    HIL_SPIDER4_PROGRAM="${CMAKE_SOURCE_DIR}/planner/programs/spider4-milling.gcode")
  # What it installs and what it runs must be built first.
  add_dependencies(test_own_controller hil_dds hil_idl_fastdds hil_idl_cyclonedds hil_deploy_profiles
                   hil-launch hil-supervisor hil-plant hil-controller hil-planner)
  gtest_discover_tests(test_own_controller DISCOVERY_TIMEOUT 60
                       PROPERTIES LABELS "supervisor_integration_install" TIMEOUT 600)
endif()

if(HIL_WITH_DDS)
  # The tools around runs, with real processes (test_tools.cpp): `hil reproduce --sets` and its
  # refusals, supervisor/report.py on a run folder, and `./hil bench realtime` (real time, on
  # pinned domain 59: runs alone through the SERIAL filter).
  hil_add_gtest(test_tools SOURCES test_tools.cpp LIBS hil_subprocess nlohmann_json::nlohmann_json yaml-cpp
                LABELS "supervisor;integration" SERIAL "*RealTime*")
  target_compile_definitions(test_tools PRIVATE HIL_LAUNCH="$<TARGET_FILE:hil-launch>"
                             HIL_TEST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
                             HIL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                             HIL_BUILD_DIR="${CMAKE_BINARY_DIR}")
  add_dependencies(test_tools hil-launch hil-supervisor)
  foreach(t hil-plant hil-controller hil-planner hil_bench_roundtrip)
    if(TARGET ${t})
      add_dependencies(test_tools ${t})
    endif()
  endforeach()
endif()

if(HIL_WITH_DDS)
  # The live view in headless Chromium (Debian's chromium and chromium-driver, driven over the
  # WebDriver protocol with urllib): `hil run --view` of a lockstep run on pinned domain 1, the
  # page's swap button, and the page's RMSE and samples against summary.json.
  add_test(NAME LiveView.PageFollowsTheRunSwapsAndMatchesTheSummary
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_live_view.py --launch $<TARGET_FILE:hil-launch>
                   --scenario ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/live-view.yaml --domain 1
                   --out ${CMAKE_CURRENT_BINARY_DIR}/live-view-run)
  # Alone: beside it (Chromium drawing 20 times a second, two views, a run and a replay) the
  # default DDS lockstep run had 11 answers later than its 2 s step timeout and moved off its
  # pinned figures, and this run's standby took the plant for a step (a lease on the wall clock).
  set_tests_properties(LiveView.PageFollowsTheRunSwapsAndMatchesTheSummary PROPERTIES
                       LABELS "supervisor_integration_browser" TIMEOUT 300 RUN_SERIAL TRUE)

  # DDS Security: a secured lockstep run on a free domain, three intruders at strength 1000
  # (no certificate; a valid identity without the permission; the same with permissions it
  # signed itself), on each vendor.
  foreach(vendor fastdds cyclonedds)
    add_test(NAME Security.IntrudersNeverHaveACommandApplied.${vendor}
             COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_security.py --launch $<TARGET_FILE:hil-launch>
                     --controller $<TARGET_FILE:hil-controller> --batch $<TARGET_FILE:hil-batch>
                     --scenario ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/security.yaml --vendor ${vendor})
    set_tests_properties(Security.IntrudersNeverHaveACommandApplied.${vendor} PROPERTIES
                         LABELS "supervisor_integration_security" TIMEOUT 400)
  endforeach()
endif()
