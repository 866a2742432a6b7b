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
