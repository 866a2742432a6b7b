# Transport-free plant simulator: the true robot, friction, encoders, saturation and safe stop.
add_library(hil_plant_sim src/config.cpp src/encoder.cpp src/integrator.cpp src/plant.cpp)
target_include_directories(hil_plant_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hil_plant_sim PUBLIC hil_robots Eigen3::Eigen PRIVATE spdlog::spdlog hil_yaml)
target_compile_options(hil_plant_sim PRIVATE ${HIL_WARNINGS})

# The plant process: the simulator behind DDS. The node is a library so tests can use its
# transport-free pieces (options → config, the contact-wrench schedule, jitter percentiles).
# The plant's step without transport (PlantLoop: the arbiter, the wrench schedule, the records),
# paced over DDS by hil_plant_node and driven in one process by the batch runner.
add_library(hil_plant_loop src/plant_loop.cpp src/command_arbiter.cpp)
target_include_directories(hil_plant_loop PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(hil_plant_loop PUBLIC hil_plant_sim hil_wire PRIVATE spdlog::spdlog)
target_compile_options(hil_plant_loop PRIVATE ${HIL_WARNINGS})

if(HIL_WITH_DDS)
  add_library(hil_plant_node src/plant_node.cpp)
  target_link_libraries(hil_plant_node PUBLIC hil_plant_loop hil_dds CLI11::CLI11 PRIVATE spdlog::spdlog)
  target_compile_options(hil_plant_node PRIVATE ${HIL_WARNINGS})

  add_executable(hil-plant src/plant_main.cpp)
  target_link_libraries(hil-plant PRIVATE hil_plant_node spdlog::spdlog)
  target_compile_options(hil-plant PRIVATE ${HIL_WARNINGS})
endif()
