# Control laws of both papers as transport-free components (no DDS). The controller process
# that runs one of them over DDS, with exclusive ownership and hot standby, comes with the DDS
# layer and links this library.
file(GLOB HIL_CONTROL_LAW_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(hil_control_laws ${HIL_CONTROL_LAW_SOURCES})
target_include_directories(hil_control_laws PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hil_control_laws PUBLIC hil_robots Eigen3::Eigen PRIVATE spdlog::spdlog yaml-cpp)
target_compile_options(hil_control_laws PRIVATE ${HIL_WARNINGS})
# Shipped gains: controller/gains/<robot>/<law>.yaml; overridable at run time with HIL_GAINS_DIR.
target_compile_definitions(hil_control_laws PRIVATE HIL_CONTROLLER_GAINS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/gains")
