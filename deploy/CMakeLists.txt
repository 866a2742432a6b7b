# The loopback defaults are compiled into the binaries so that a process started from any
# directory keeps DDS on 127.0.0.1; the XML files stay the one place they are written.
set(HIL_FASTDDS_LOOPBACK_FILE ${CMAKE_CURRENT_SOURCE_DIR}/fastdds-loopback.xml)
set(HIL_CYCLONEDDS_LOOPBACK_FILE ${CMAKE_CURRENT_SOURCE_DIR}/cyclonedds-loopback.xml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${HIL_FASTDDS_LOOPBACK_FILE} ${HIL_CYCLONEDDS_LOOPBACK_FILE})
file(READ ${HIL_FASTDDS_LOOPBACK_FILE} HIL_FASTDDS_LOOPBACK_XML)
file(READ ${HIL_CYCLONEDDS_LOOPBACK_FILE} HIL_CYCLONEDDS_LOOPBACK_XML)
configure_file(loopback_profiles.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/loopback_profiles.cpp @ONLY)
add_library(hil_deploy_profiles STATIC ${CMAKE_CURRENT_BINARY_DIR}/loopback_profiles.cpp)
set_target_properties(hil_deploy_profiles PROPERTIES POSITION_INDEPENDENT_CODE ON)
