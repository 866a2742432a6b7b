# hil_fuzz_target(NAME SOURCES src... [INCLUDES dir...] [DEFINES def...] [LIBS target...] [LINK flag...])
# A fuzz target built with libFuzzer (address and undefined sanitizers too) when clang is there,
# else as a replay driver over files (tests/planner/fuzz_replay_main.cpp). The project compiler
# may be GCC: then each source gets its own clang call, so that ninja builds them in parallel
# (one call for all of them took 5 min here), linked with LINK (e.g. -lyaml-cpp); with clang as
# the project compiler, or for the replay driver, LIBS are linked as targets.
# Sets NAME_EXE (the program to run) and NAME_LIBFUZZER (ON/OFF) in the caller's scope.
find_program(HIL_CLANGXX NAMES clang++-14 clang++)

function(hil_fuzz_target name)
  cmake_parse_arguments(F "" "" "SOURCES;INCLUDES;DEFINES;LIBS;LINK" ${ARGN})
  set(sanitizers -fsanitize=fuzzer,address,undefined)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    add_executable(${name} ${F_SOURCES})
    target_include_directories(${name} PRIVATE ${F_INCLUDES})
    target_compile_definitions(${name} PRIVATE ${F_DEFINES})
    target_link_libraries(${name} PRIVATE Eigen3::Eigen ${F_LIBS})
    target_compile_options(${name} PRIVATE ${sanitizers})
    target_link_options(${name} PRIVATE ${sanitizers})
    set(exe $<TARGET_FILE:${name}>)
    set(libfuzzer ON)
  elseif(HIL_CLANGXX)
    get_target_property(eigen_include Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
    set(flags -std=c++20 -O1 -g ${sanitizers})
    set(cflags ${flags} -isystem ${eigen_include})
    foreach(i ${F_INCLUDES})
      list(APPEND cflags -I${i})
    endforeach()
    foreach(d ${F_DEFINES})
      list(APPEND cflags -D${d})
    endforeach()
    set(objdir ${CMAKE_CURRENT_BINARY_DIR}/${name}_objs)
    set(objects)
    foreach(src ${F_SOURCES})
      # Named by folder too: controller/src and robots/src both have a factory.cpp.
      get_filename_component(stem ${src} NAME_WE)
      get_filename_component(dir ${src} DIRECTORY)
      get_filename_component(dir ${dir} DIRECTORY)
      get_filename_component(dir ${dir} NAME)
      set(obj ${objdir}/${dir}_${stem}.o)
      add_custom_command(
        OUTPUT ${obj}
        COMMAND ${CMAKE_COMMAND} -E make_directory ${objdir}
        COMMAND ${HIL_CLANGXX} ${cflags} -MD -MF ${obj}.d -c ${src} -o ${obj}
        DEPENDS ${src}
        # The headers too (Ninja reads the depfile): a changed struct otherwise left a stale object
        # beside fresh ones, and the fuzzer died in AddressSanitizer on a layout mismatch.
        DEPFILE ${obj}.d
        COMMENT "Compiling ${src} for the libFuzzer target ${name} with ${HIL_CLANGXX}"
        VERBATIM)
      list(APPEND objects ${obj})
    endforeach()
    set(exe ${CMAKE_CURRENT_BINARY_DIR}/lib${name})
    add_custom_command(
      OUTPUT ${exe}
      COMMAND ${HIL_CLANGXX} ${flags} ${objects} ${F_LINK} -o ${exe}
      DEPENDS ${objects}
      COMMENT "Linking the libFuzzer target ${name}"
      VERBATIM)
    add_custom_target(${name} ALL DEPENDS ${exe})
    set(libfuzzer ON)
  else()
    add_executable(${name} ${F_SOURCES} ${CMAKE_SOURCE_DIR}/tests/planner/fuzz_replay_main.cpp)
    target_include_directories(${name} PRIVATE ${F_INCLUDES})
    target_compile_definitions(${name} PRIVATE ${F_DEFINES})
    target_link_libraries(${name} PRIVATE Eigen3::Eigen ${F_LIBS})
    set(exe $<TARGET_FILE:${name}>)
    set(libfuzzer OFF)
  endif()
  set(${name}_EXE ${exe} PARENT_SCOPE)
  set(${name}_LIBFUZZER ${libfuzzer} PARENT_SCOPE)
endfunction()
