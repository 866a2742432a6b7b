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
file(GLOB HIL_FUZZ_YAML_ROBOTS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/robots/src/*.cpp)
set(HIL_FUZZ_YAML_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_yaml.cpp ${HIL_FUZZ_YAML_READERS} ${HIL_FUZZ_YAML_ROBOTS})
set(HIL_FUZZ_YAML_INCLUDES
    ${CMAKE_SOURCE_DIR}/supervisor/include ${CMAKE_SOURCE_DIR}/controller/include
    ${CMAKE_SOURCE_DIR}/plant/include ${CMAKE_SOURCE_DIR}/robots/include)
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

find_program(HIL_CLANGXX NAMES clang++-14 clang++)
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  add_executable(fuzz_yaml ${HIL_FUZZ_YAML_SOURCES})
  target_include_directories(fuzz_yaml PRIVATE ${HIL_FUZZ_YAML_INCLUDES})
  target_compile_definitions(fuzz_yaml PRIVATE ${HIL_FUZZ_YAML_DEFINES})
  target_link_libraries(fuzz_yaml PRIVATE Eigen3::Eigen yaml-cpp)
  target_compile_options(fuzz_yaml PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_yaml PRIVATE -fsanitize=fuzzer,address,undefined)
  set(HIL_FUZZ_YAML_EXE $<TARGET_FILE:fuzz_yaml>)
  set(HIL_FUZZ_YAML_LIBFUZZER ON)
elseif(HIL_CLANGXX)
  # One clang call per source, so that ninja builds them in parallel (one call for all took 5 min
  # on this machine).
  get_target_property(HIL_EIGEN_INCLUDE Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
  set(flags -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined)
  set(cflags ${flags} -isystem ${HIL_EIGEN_INCLUDE})
  foreach(i ${HIL_FUZZ_YAML_INCLUDES})
    list(APPEND cflags -I${i})
  endforeach()
  foreach(d ${HIL_FUZZ_YAML_DEFINES})
    list(APPEND cflags -D${d})
  endforeach()
  set(objects)
  foreach(src ${HIL_FUZZ_YAML_SOURCES})
    # Named by folder too: controller/src and robots/src both have a factory.cpp.
    get_filename_component(stem ${src} NAME_WE)
    get_filename_component(dir ${src} DIRECTORY)
    get_filename_component(dir ${dir} DIRECTORY)
    get_filename_component(dir ${dir} NAME)
    set(stem ${dir}_${stem})
    set(obj ${CMAKE_CURRENT_BINARY_DIR}/fuzz_yaml_objs/${stem}.o)
    add_custom_command(
      OUTPUT ${obj}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/fuzz_yaml_objs
      COMMAND ${HIL_CLANGXX} ${cflags} -c ${src} -o ${obj}
      DEPENDS ${src}
      IMPLICIT_DEPENDS CXX ${src}
      COMMENT "Compiling ${src} for the libFuzzer target fuzz_yaml with ${HIL_CLANGXX}"
      VERBATIM)
    list(APPEND objects ${obj})
  endforeach()
  set(HIL_FUZZ_YAML_EXE ${CMAKE_CURRENT_BINARY_DIR}/libfuzzer_yaml)
  add_custom_command(
    OUTPUT ${HIL_FUZZ_YAML_EXE}
    COMMAND ${HIL_CLANGXX} ${flags} ${objects} -lyaml-cpp -o ${HIL_FUZZ_YAML_EXE}
    DEPENDS ${objects}
    COMMENT "Linking the libFuzzer target fuzz_yaml"
    VERBATIM)
  add_custom_target(fuzz_yaml ALL DEPENDS ${HIL_FUZZ_YAML_EXE})
  set(HIL_FUZZ_YAML_LIBFUZZER ON)
else()
  add_executable(fuzz_yaml ${HIL_FUZZ_YAML_SOURCES} ${CMAKE_SOURCE_DIR}/tests/planner/fuzz_replay_main.cpp)
  target_include_directories(fuzz_yaml PRIVATE ${HIL_FUZZ_YAML_INCLUDES})
  target_compile_definitions(fuzz_yaml PRIVATE ${HIL_FUZZ_YAML_DEFINES})
  target_link_libraries(fuzz_yaml PRIVATE Eigen3::Eigen yaml-cpp)
  set(HIL_FUZZ_YAML_EXE $<TARGET_FILE:fuzz_yaml>)
  set(HIL_FUZZ_YAML_LIBFUZZER OFF)
endif()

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
