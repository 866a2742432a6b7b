# Process management shared by the launcher and the tests that drive real processes.
add_library(hil_subprocess src/subprocess.cpp)
target_include_directories(hil_subprocess PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(hil_subprocess PRIVATE ${HIL_WARNINGS})
