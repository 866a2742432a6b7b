# The vendor-neutral pub/sub layer. Only dds/src includes vendor headers.
add_library(hil_dds
  src/participant.cpp
  src/qos.cpp
  src/node.cpp
  src/fastdds_backend.cpp
  src/cyclonedds_backend.cpp)
target_include_directories(hil_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(hil_dds
  PUBLIC Eigen3::Eigen Threads::Threads CLI11::CLI11 spdlog::spdlog
  PRIVATE hil_idl_fastdds hil_idl_cyclonedds hil_deploy_profiles)
target_compile_options(hil_dds PRIVATE ${HIL_WARNINGS})
