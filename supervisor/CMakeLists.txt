# Process management shared by the launcher and the tests that drive real processes.
add_library(hil_subprocess src/subprocess.cpp)
target_include_directories(hil_subprocess PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(hil_subprocess PRIVATE ${HIL_WARNINGS})

# The milling contact-force model (transport-free).
add_library(hil_milling src/milling.cpp)
target_include_directories(hil_milling PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hil_milling PUBLIC Eigen3::Eigen)
target_compile_options(hil_milling PRIVATE ${HIL_WARNINGS})

# Scenario files, the papers' error criteria and the registry of runs going on (transport-free).
add_library(hil_supervisor_core src/scenario.cpp src/metrics.cpp src/run_registry.cpp)
target_include_directories(hil_supervisor_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hil_supervisor_core PUBLIC Eigen3::Eigen hil_plant_sim PRIVATE hil_control_laws hil_yaml nlohmann_json::nlohmann_json)
target_compile_options(hil_supervisor_core PRIVATE ${HIL_WARNINGS})
target_compile_definitions(hil_supervisor_core PRIVATE HIL_PROJECT_ROOT="${CMAKE_SOURCE_DIR}")

# The record of a run, its contact wrenches and its figures beside the papers', transport-free:
# hil-supervisor feeds them from DDS, the batch runner from the plant loop in the same process.
add_library(hil_run_core src/run_recorder.cpp src/plan_matcher.cpp src/topic_record.cpp src/disturbance_feed.cpp src/run_plan.cpp
            src/paper_comparison.cpp src/run_recovery.cpp)
target_include_directories(hil_run_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hil_run_core PUBLIC hil_supervisor_core hil_milling hil_wire hil_robots hil_planner hil_plant_loop
                      nlohmann_json::nlohmann_json PRIVATE hil_control_laws spdlog::spdlog SQLite::SQLite3)
target_compile_options(hil_run_core PRIVATE ${HIL_WARNINGS})

if(HIL_WITH_DDS)
  # One run in one process (hil-batch; `hil batch` runs many): the plant loop, the control loops
  # and the record without a participant. Links hil_dds only for the loop timing and QoS depths.
  add_library(hil_batch src/batch_run.cpp src/batch_sweep.cpp src/replay.cpp)
  target_link_libraries(hil_batch PUBLIC hil_run_core PRIVATE hil_plant_loop hil_control_loop hil_dds hil_subprocess
                        spdlog::spdlog)
  target_compile_options(hil_batch PRIVATE ${HIL_WARNINGS})
  add_executable(hil-batch src/batch_main.cpp)
  target_link_libraries(hil-batch PRIVATE hil_batch hil_dds CLI11::CLI11 spdlog::spdlog)
  target_compile_options(hil-batch PRIVATE ${HIL_WARNINGS})

  add_executable(hil-supervisor src/supervisor_main.cpp src/supervisor_node.cpp)
  target_link_libraries(hil-supervisor PRIVATE hil_run_core hil_supervisor_core hil_milling hil_planner hil_dds
                        CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json)
  target_compile_options(hil-supervisor PRIVATE ${HIL_WARNINGS})

  # The verbs on a running run (hil swap, retire, inject, a stop), shared by hil-launch and hil-view.
  add_library(hil_run_tools src/run_tools.cpp src/security_folder.cpp)
  target_include_directories(hil_run_tools PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(hil_run_tools PUBLIC hil_dds PRIVATE hil_supervisor_core hil_subprocess)
  target_compile_options(hil_run_tools PRIVATE ${HIL_WARNINGS})

  add_executable(hil-launch src/launch_main.cpp src/launcher.cpp src/paper_sets.cpp)
  target_link_libraries(hil-launch PRIVATE hil_run_tools hil_batch hil_run_core hil_plant_node hil_supervisor_core hil_subprocess hil_dds hil_planner
                        CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json hil_yaml)
  target_compile_options(hil-launch PRIVATE ${HIL_WARNINGS})
  target_compile_definitions(hil-launch PRIVATE HIL_BUILD_DIR="${CMAKE_BINARY_DIR}")
  add_dependencies(hil-launch hil-batch)  # `hil batch` starts it
endif()

# The live view (hil-view; `hil view`, `hil run --view`): the store and the HTTP server are
# transport-free (a replay feeds them too). Debian's cpp-httplib is a compiled library whose
# pkg-config file carries the OpenSSL/zlib/brotli defines it was built with: the header's
# classes must be seen with them.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
add_library(hil_live_view src/live_view.cpp src/live_view_server.cpp)
target_include_directories(hil_live_view PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hil_live_view PUBLIC hil_run_core hil_supervisor_core hil_wire nlohmann_json::nlohmann_json
                      PRIVATE PkgConfig::CPP_HTTPLIB hil_control_laws hil_robots spdlog::spdlog Threads::Threads)
target_compile_options(hil_live_view PRIVATE ${HIL_WARNINGS})
if(HIL_WITH_DDS)
  add_executable(hil-view src/view_main.cpp src/view_session.cpp)
  target_link_libraries(hil-view PRIVATE hil_live_view hil_run_tools hil_run_core hil_supervisor_core hil_dds CLI11::CLI11
                        spdlog::spdlog nlohmann_json::nlohmann_json)
  target_compile_options(hil-view PRIVATE ${HIL_WARNINGS})
  target_compile_definitions(hil-view PRIVATE HIL_VIEW_ASSETS="${CMAKE_CURRENT_SOURCE_DIR}/view")
  add_dependencies(hil-launch hil-view)  # `hil view` and `hil run --view` start it
endif()
