# One IDL, two generators. Each writes its own hil.h, so each gets its own output directory.
set(HIL_IDL_FILE ${CMAKE_CURRENT_SOURCE_DIR}/hil.idl CACHE INTERNAL "")
# Installed generated headers: <prefix>/include/hil_idl/{fastdds,cyclonedds}_types/, included as
# "fastdds_types/hil.h" and "cyclonedds_types/hil.h" as in the build tree.
set(HIL_INSTALL_IDL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/hil_idl)
add_subdirectory(fastdds)
add_subdirectory(cyclonedds)

# Both vendors' types for find_package(hil): hil::idl_fastdds, hil::idl_cyclonedds (the export
# set and the package config are written in dds/CMakeLists.txt).
set_target_properties(hil_idl_fastdds PROPERTIES EXPORT_NAME idl_fastdds)
set_target_properties(hil_idl_cyclonedds PROPERTIES EXPORT_NAME idl_cyclonedds)
add_library(hil::idl_fastdds ALIAS hil_idl_fastdds)
add_library(hil::idl_cyclonedds ALIAS hil_idl_cyclonedds)
install(TARGETS hil_idl_fastdds hil_idl_cyclonedds EXPORT hilTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
