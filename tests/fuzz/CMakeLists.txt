# Fuzz target for the YAML readers (tests/fuzz/fuzz_yaml.cpp), built like the G-code one
# (tests/planner/CMakeLists.txt): with libFuzzer when clang is there, else as a replay driver.
# The readers are compiled into the target, instrumented; yaml-cpp is the system's, not
# instrumented, hence the dictionary of YAML syntax.
set(HIL_FUZZ_YAML_READERS
    ${CMAKE_SOURCE_DIR}/supervisor/src/scenario.cpp
    ${CMAKE_SOURCE_DIR}/controller/src/gains_yaml.cpp
    ${CMAKE_SOURCE_DIR}/controller/src/arrow_pid.cpp
    ${CMAKE_SOURCE_DIR}/controller/src/spider4_laws.cpp
    ${CMAKE_SOURCE_DIR}/controller/src/factory.cpp
    ${CMAKE_SOURCE_DIR}/plant/src/config.cpp)
set(HIL_FUZZ_YAML_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_yaml.cpp ${HIL_FUZZ_YAML_READERS} ${HIL_ROBOTS_FUZZ_SOURCES})
set(HIL_FUZZ_YAML_INCLUDES
    ${CMAKE_SOURCE_DIR}/supervisor/include ${CMAKE_SOURCE_DIR}/controller/include
    ${CMAKE_SOURCE_DIR}/plant/include ${HIL_ROBOTS_FUZZ_INCLUDES})
set(HIL_FUZZ_YAML_DEFINES
    HIL_PROJECT_ROOT="${CMAKE_SOURCE_DIR}" HIL_ROBOTS_DIR="${CMAKE_SOURCE_DIR}/robots"
    HIL_CONTROLLER_GAINS_DIR="${CMAKE_SOURCE_DIR}/controller/gains")

# Seed corpus from the project's own files. The first byte of an input picks the reader
# (byte % 5: d scenario, e gains, a plant config, b ARROW parameters, c SPIDER4 parameters) and
# the second the gains' robot and law (byte % 7: '1' arrow pid ... '7' spider4 rise_ff_ag).
set(HIL_FUZZ_YAML_SEEDS ${CMAKE_CURRENT_BINARY_DIR}/fuzz_yaml_seeds)
set(HIL_FUZZ_YAML_CORPUS ${CMAKE_CURRENT_BINARY_DIR}/fuzz_yaml_corpus)
file(MAKE_DIRECTORY ${HIL_FUZZ_YAML_SEEDS} ${HIL_FUZZ_YAML_CORPUS})
# Inputs that once broke a reader (a list or a mapping as a key: yaml-cpp's BadConversion
# escaped, naming no file), and a null key beside them.
set(HIL_FUZZ_YAML_REGRESSIONS ${CMAKE_CURRENT_SOURCE_DIR}/regressions)
function(hil_fuzz_seed prefix file)
  file(READ ${file} content)
  get_filename_component(stem ${file} NAME_WE)
  get_filename_component(dir ${file} DIRECTORY)
  get_filename_component(dir ${dir} NAME)
  file(WRITE ${HIL_FUZZ_YAML_SEEDS}/${dir}-${stem}.yaml "${prefix}${content}")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${file})
endfunction()
file(GLOB HIL_FUZZ_SCENARIOS ${CMAKE_SOURCE_DIR}/supervisor/scenarios/*.yaml
     ${CMAKE_SOURCE_DIR}/supervisor/scenarios/*/*.yaml ${CMAKE_SOURCE_DIR}/tests/supervisor/scenarios/*.yaml)
foreach(f ${HIL_FUZZ_SCENARIOS})
  hil_fuzz_seed("d-" ${f})
endforeach()
set(law_index 1)
foreach(rl arrow/pid arrow/pidff spider4/pid spider4/pid_ff spider4/rise spider4/rise_ff spider4/rise_ff_ag)
  hil_fuzz_seed("e${law_index}" ${CMAKE_SOURCE_DIR}/controller/gains/${rl}.yaml)
  math(EXPR law_index "${law_index} + 1")
endforeach()
file(GLOB HIL_FUZZ_PLANT_SEEDS ${CMAKE_CURRENT_SOURCE_DIR}/seeds/plant-*.yaml)
foreach(f ${HIL_FUZZ_PLANT_SEEDS})
  hil_fuzz_seed("a-" ${f})
endforeach()
hil_fuzz_seed("b-" ${CMAKE_SOURCE_DIR}/robots/arrow/arrow.yaml)
hil_fuzz_seed("c-" ${CMAKE_SOURCE_DIR}/robots/spider4/spider4.yaml)

include(${CMAKE_SOURCE_DIR}/tests/support/libfuzzer.cmake)
hil_fuzz_target(fuzz_yaml SOURCES ${HIL_FUZZ_YAML_SOURCES} INCLUDES ${HIL_FUZZ_YAML_INCLUDES}
                DEFINES ${HIL_FUZZ_YAML_DEFINES} LIBS yaml-cpp LINK -lyaml-cpp)
set(HIL_FUZZ_YAML_EXE ${fuzz_yaml_EXE})
set(HIL_FUZZ_YAML_LIBFUZZER ${fuzz_yaml_LIBFUZZER})

# The short run is part of the suite (label fuzz); the long one (label fuzz_long, 10 min) is run by
# hand: ctest --test-dir build -L fuzz_long. ./hil test leaves it out (-LE fuzz_long).
# -timeout is per input and catches a hang, generous for a loaded 2-core machine.
if(HIL_FUZZ_YAML_LIBFUZZER)
  set(HIL_FUZZ_YAML_ARGS -timeout=30 -rss_limit_mb=2048 -print_final_stats=1
                         -dict=${CMAKE_CURRENT_SOURCE_DIR}/yaml.dict ${HIL_FUZZ_YAML_CORPUS} ${HIL_FUZZ_YAML_SEEDS}
                         ${HIL_FUZZ_YAML_REGRESSIONS})
  add_test(NAME fuzz_yaml COMMAND ${HIL_FUZZ_YAML_EXE} -max_total_time=10 ${HIL_FUZZ_YAML_ARGS})
  add_test(NAME fuzz_yaml_long COMMAND ${HIL_FUZZ_YAML_EXE} -max_total_time=600 ${HIL_FUZZ_YAML_ARGS})
  set_tests_properties(fuzz_yaml_long PROPERTIES LABELS "fuzz_long" TIMEOUT 900)
else()
  add_test(NAME fuzz_yaml COMMAND ${HIL_FUZZ_YAML_EXE} ${HIL_FUZZ_YAML_SEEDS} ${HIL_FUZZ_YAML_REGRESSIONS})
endif()
set_tests_properties(fuzz_yaml PROPERTIES LABELS "fuzz" TIMEOUT 120)

# The suite's 10 s run of a target without a seed corpus of its own (label fuzz) and a 600 s one
# (label fuzz_long), over a corpus in the build tree; extra libFuzzer flags after `replay_dir`,
# the files the replay driver (no clang) runs instead.
function(hil_fuzz_tests name replay_dir)
  set(corpus ${CMAKE_CURRENT_BINARY_DIR}/${name}_corpus)
  file(MAKE_DIRECTORY ${corpus})
  if(${name}_LIBFUZZER)
    set(args ${ARGN} -timeout=30 -rss_limit_mb=2048 -print_final_stats=1 ${corpus})
    add_test(NAME ${name} COMMAND ${${name}_EXE} -max_total_time=10 ${args})
    add_test(NAME ${name}_long COMMAND ${${name}_EXE} -max_total_time=600 ${args})
    set_tests_properties(${name}_long PROPERTIES LABELS "fuzz_long" TIMEOUT 900)
  else()
    add_test(NAME ${name} COMMAND ${${name}_EXE} ${replay_dir})
  endif()
  set_tests_properties(${name} PROPERTIES LABELS "fuzz" TIMEOUT 120)
endfunction()

# What reaches the plant from DDS (tests/fuzz/fuzz_plant_input.cpp): commands and wrenches of any
# length and any doubles, safe stops and re-arms, between steps, on both robots. No seed corpus:
# the input is a byte stream of operations, which libFuzzer explores from nothing.
hil_fuzz_target(fuzz_plant_input
                SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_plant_input.cpp ${CMAKE_SOURCE_DIR}/plant/src/plant.cpp
                        ${CMAKE_SOURCE_DIR}/plant/src/integrator.cpp ${CMAKE_SOURCE_DIR}/plant/src/encoder.cpp
                        ${CMAKE_SOURCE_DIR}/plant/src/config.cpp ${HIL_ROBOTS_FUZZ_SOURCES}
                INCLUDES ${CMAKE_SOURCE_DIR}/plant/include ${CMAKE_SOURCE_DIR}/tests/support ${HIL_ROBOTS_FUZZ_INCLUDES}
                DEFINES HIL_ROBOTS_DIR="${CMAKE_SOURCE_DIR}/robots"
                LIBS yaml-cpp spdlog::spdlog LINK -lyaml-cpp -lfmt)
# Up to 512 bytes from the start (about 100 periods of operations): the default length control
# kept inputs at 17 bytes after 2 min, a few periods each. The replay driver has no corpus of its
# own: any bytes are operations, so it replays the plant-config seeds (short files) as such.
hil_fuzz_tests(fuzz_plant_input ${CMAKE_CURRENT_SOURCE_DIR}/seeds -max_len=512 -len_control=0)

# Run control as any participant may send it (tests/fuzz/fuzz_run_control.cpp): the run protocol's
# checks (dds/src/run_dispatcher.cpp) must hand each verb only what its contract allows. Inputs up
# to 64 KB, so that the memory of commands seen (4,096) is passed and its bound checked.
hil_fuzz_target(fuzz_run_control
                SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_run_control.cpp ${CMAKE_SOURCE_DIR}/dds/src/run_dispatcher.cpp
                INCLUDES ${CMAKE_SOURCE_DIR}/dds/include ${CMAKE_SOURCE_DIR}/tests/support
                LIBS spdlog::spdlog LINK -lfmt)
hil_fuzz_tests(fuzz_run_control ${CMAKE_CURRENT_SOURCE_DIR}/seeds -max_len=65536)
