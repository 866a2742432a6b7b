# Transport-free plant simulator: the true robot, friction, encoders, saturation and safe stop.
# No executable here: the plant process comes with the DDS layer, which wraps hil_plant_sim.
file(GLOB HIL_PLANT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(hil_plant_sim ${HIL_PLANT_SOURCES})
target_include_directories(hil_plant_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hil_plant_sim PUBLIC hil_robots Eigen3::Eigen PRIVATE spdlog::spdlog yaml-cpp)
target_compile_options(hil_plant_sim PRIVATE ${HIL_WARNINGS})
