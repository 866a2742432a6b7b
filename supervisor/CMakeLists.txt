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
add_library(hil_run_core src/run_recorder.cpp src/disturbance_feed.cpp src/run_plan.cpp src/paper_comparison.cpp)
target_include_directories(hil_run_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hil_run_core PUBLIC hil_supervisor_core hil_milling hil_wire hil_robots hil_planner hil_plant_loop
                      nlohmann_json::nlohmann_json PRIVATE hil_control_laws spdlog::spdlog)
target_compile_options(hil_run_core PRIVATE ${HIL_WARNINGS})

if(HIL_WITH_DDS)
  # One run in one process (hil-batch; `hil batch` runs many): the plant loop, the control loops
  # and the record without a participant. Links hil_dds only for the loop timing and QoS depths.
  add_library(hil_batch src/batch_run.cpp src/batch_sweep.cpp)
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

  add_executable(hil-launch src/launch_main.cpp)
  target_link_libraries(hil-launch PRIVATE hil_batch hil_run_core hil_plant_node hil_supervisor_core hil_subprocess hil_dds hil_planner
                        CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json hil_yaml)
  target_compile_options(hil-launch PRIVATE ${HIL_WARNINGS})
  target_compile_definitions(hil-launch PRIVATE HIL_BUILD_DIR="${CMAKE_BINARY_DIR}")
  add_dependencies(hil-launch hil-batch)  # `hil batch` starts it
endif()
