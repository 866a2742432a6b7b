# Control laws of both papers as transport-free components (no DDS), and the controller process
# hil-controller that runs one of them over DDS, as owner or hot standby.
add_library(hil_control_laws src/arrow_pid.cpp src/factory.cpp src/gains_yaml.cpp src/spider4_laws.cpp)
target_include_directories(hil_control_laws PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hil_control_laws PUBLIC hil_robots Eigen3::Eigen PRIVATE spdlog::spdlog hil_yaml)
target_compile_options(hil_control_laws PRIVATE ${HIL_WARNINGS})
# Shipped gains: controller/gains/<robot>/<law>.yaml; overridable at run time with HIL_GAINS_DIR.
target_compile_definitions(hil_control_laws PRIVATE HIL_CONTROLLER_GAINS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/gains")

# The per-sample function without transport (ControlLoop, ReferenceBuffer, SwapSchedule), served
# over DDS by hil_controller_node and driven in one process by the batch runner.
add_library(hil_control_loop src/control_loop.cpp)
target_include_directories(hil_control_loop PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(hil_control_loop PUBLIC hil_control_laws hil_wire)
target_compile_options(hil_control_loop PRIVATE ${HIL_WARNINGS})

if(HIL_WITH_DDS)
  # The node as a library so tests can drive its per-sample path in-process.
  add_library(hil_controller_node src/controller_node.cpp src/realtime.cpp)
  target_link_libraries(hil_controller_node PUBLIC hil_control_loop hil_dds CLI11::CLI11 PRIVATE spdlog::spdlog Threads::Threads)
  target_compile_options(hil_controller_node PRIVATE ${HIL_WARNINGS})

  add_executable(hil-controller src/controller_main.cpp)
  target_link_libraries(hil-controller PRIVATE hil_controller_node hil_dds CLI11::CLI11 spdlog::spdlog)
  target_compile_options(hil-controller PRIVATE ${HIL_WARNINGS})
endif()
