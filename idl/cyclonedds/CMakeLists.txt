# idlc writes hil.c/hil.h (C); hence the project enables C. idlc_generate makes an INTERFACE
# target carrying the sources; link it PRIVATE so the C file is compiled here once. Build tree
# only: it names generated files, so it cannot be exported, and the static library holds them.
idlc_generate(TARGET hil_idl_cyclonedds_gen FILES ${HIL_IDL_FILE})
add_library(hil_idl_cyclonedds STATIC)
target_link_libraries(hil_idl_cyclonedds PRIVATE $<BUILD_INTERFACE:hil_idl_cyclonedds_gen> PUBLIC CycloneDDS::ddsc)
# Included as "cyclonedds_types/hil.h": fastddsgen also writes a hil.h.
set(inc ${CMAKE_CURRENT_BINARY_DIR}/include)
file(MAKE_DIRECTORY ${inc})
file(CREATE_LINK ${CMAKE_CURRENT_BINARY_DIR} ${inc}/cyclonedds_types SYMBOLIC)
target_include_directories(hil_idl_cyclonedds PUBLIC $<BUILD_INTERFACE:${inc}> $<INSTALL_INTERFACE:${HIL_INSTALL_IDL_INCLUDEDIR}>)
set_target_properties(hil_idl_cyclonedds PROPERTIES POSITION_INDEPENDENT_CODE ON)
# Installed as <prefix>/include/hil_idl/cyclonedds_types/hil.h (idl/CMakeLists.txt exports the target).
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/hil.h DESTINATION ${HIL_INSTALL_IDL_INCLUDEDIR}/cyclonedds_types)
