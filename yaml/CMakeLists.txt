# The one strict YAML reader (hil/yaml/strict.hpp): robot parameters, gains, plant configs,
# scenarios and the reproduction sets all read through it.
add_library(hil_yaml src/strict.cpp)
target_include_directories(hil_yaml PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hil_yaml PUBLIC yaml-cpp)
target_compile_options(hil_yaml PRIVATE ${HIL_WARNINGS})
