add_executable(hil_dds_probe dds_probe.cpp)
target_link_libraries(hil_dds_probe PRIVATE hil_dds CLI11::CLI11 spdlog::spdlog)
target_compile_options(hil_dds_probe PRIVATE ${HIL_WARNINGS})

foreach(name test_interop test_deadline test_ownership test_loopback test_run_protocol)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp)
    set(extra_libs "")
    if(name STREQUAL "test_ownership")
      set(extra_libs hil_plant_node)  # the plant's CommandArbiter decides ownership
    endif()
    hil_add_gtest(${name} SOURCES ${name}.cpp LIBS hil_dds hil_subprocess ${extra_libs} LABELS "dds;integration")
    target_compile_definitions(${name} PRIVATE HIL_DDS_PROBE="$<TARGET_FILE:hil_dds_probe>")
    add_dependencies(${name} hil_dds_probe)
  endif()
endforeach()

add_test(NAME dds_loopback_only
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/loopback_only.sh $<TARGET_FILE:test_interop> $<TARGET_FILE:hil_dds_probe>)
set_tests_properties(dds_loopback_only PROPERTIES LABELS "dds;integration;netns" TIMEOUT 120 RUN_SERIAL TRUE)

add_test(NAME dds_heartbeat_gaps
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/heartbeat_gaps.sh $<TARGET_FILE:hil-launch>
                 ${CMAKE_SOURCE_DIR}/supervisor/scenarios/default.yaml)
set_tests_properties(dds_heartbeat_gaps PROPERTIES LABELS "dds;integration;netns" TIMEOUT 180)

# Benchmark, not a test: prints round-trip figures for the README.
add_executable(hil_bench_roundtrip bench_roundtrip.cpp)
target_link_libraries(hil_bench_roundtrip PRIVATE hil_dds hil_subprocess hil_supervisor_core CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json)
target_compile_options(hil_bench_roundtrip PRIVATE ${HIL_WARNINGS})

# Where a process may run: no middleware, a unit test.
hil_add_gtest(test_cpu_affinity SOURCES test_cpu_affinity.cpp LIBS hil_dds LABELS "unit")
