# One IDL, two generators. Each writes its own hil.h, so each gets its own output directory.
set(HIL_IDL_FILE ${CMAKE_CURRENT_SOURCE_DIR}/hil.idl CACHE INTERNAL "")
add_subdirectory(fastdds)
add_subdirectory(cyclonedds)
