# fastddsgen writes hil.h/.cxx and hilPubSubTypes.h/.cxx. No -typeobject: with it Cyclone -> Fast
# stops working (see shared/notes/dds-on-debian12.md). -replace, or stale files are kept silently.
find_program(FASTDDSGEN fastddsgen REQUIRED)
# Included as "fastdds_types/hil.h": Cyclone's idlc also writes a hil.h.
set(out ${CMAKE_CURRENT_BINARY_DIR}/include/fastdds_types)
set(gen ${out}/hil.cxx ${out}/hil.h ${out}/hilPubSubTypes.cxx ${out}/hilPubSubTypes.h)
add_custom_command(
  OUTPUT ${gen}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${out}
  COMMAND ${FASTDDSGEN} -replace -cs -d ${out} ${HIL_IDL_FILE}
  DEPENDS ${HIL_IDL_FILE}
  COMMENT "fastddsgen: Fast DDS types from hil.idl"
  VERBATIM)
add_library(hil_idl_fastdds STATIC ${out}/hil.cxx ${out}/hilPubSubTypes.cxx)
target_include_directories(hil_idl_fastdds PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
                                                  $<INSTALL_INTERFACE:${HIL_INSTALL_IDL_INCLUDEDIR}>)
target_include_directories(hil_idl_fastdds PRIVATE ${out})
target_link_libraries(hil_idl_fastdds PUBLIC fastrtps fastcdr)
set_target_properties(hil_idl_fastdds PROPERTIES POSITION_INDEPENDENT_CODE ON)
# Installed as <prefix>/include/hil_idl/fastdds_types/ (idl/CMakeLists.txt exports the target).
install(FILES ${out}/hil.h ${out}/hilPubSubTypes.h DESTINATION ${HIL_INSTALL_IDL_INCLUDEDIR}/fastdds_types)
