# The vendor-neutral pub/sub layer. Only dds/src includes vendor headers.
add_library(hil_dds
  src/participant.cpp
  src/qos.cpp
  src/node.cpp
  src/cpu_affinity.cpp
  src/run_protocol.cpp
  src/run_dispatcher.cpp
  src/fastdds_backend.cpp
  src/cyclonedds_backend.cpp
  src/security.cpp)
# Cyclone DDS loads its security plugins by path; Debian installs them beside libddsc.
find_path(HIL_CYCLONEDDS_SECURITY_DIR libdds_security_auth.so
          PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/libddsc0debian /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}
          NO_DEFAULT_PATH REQUIRED)
set_source_files_properties(src/cyclonedds_backend.cpp PROPERTIES
                            COMPILE_DEFINITIONS "HIL_CYCLONEDDS_SECURITY_DIR=\"${HIL_CYCLONEDDS_SECURITY_DIR}\"")
target_include_directories(hil_dds
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(hil_dds
  PUBLIC Eigen3::Eigen Threads::Threads CLI11::CLI11 spdlog::spdlog
  PRIVATE hil_idl_fastdds hil_idl_cyclonedds hil_deploy_profiles)
target_compile_options(hil_dds PRIVATE ${HIL_WARNINGS})
add_library(hil::dds ALIAS hil_dds)

# ---- find_package(hil) -----------------------------------------------------------------------
# `cmake --install BUILD --prefix P` installs hil::dds (with its headers, include/hil/dds/), the
# IDL types of both vendors (idl/CMakeLists.txt) and the loopback profiles hil::dds links, for a
# controller built outside this tree (controller/examples/own-controller/). The libraries are
# static, so hil::dds's private parts are installed and exported too (the linker needs them).
set_target_properties(hil_dds PROPERTIES EXPORT_NAME dds)
set_target_properties(hil_deploy_profiles PROPERTIES EXPORT_NAME deploy_profiles)
install(TARGETS hil_dds hil_deploy_profiles EXPORT hilTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/hil/dds DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/hil FILES_MATCHING PATTERN "*.hpp")

include(CMakePackageConfigHelpers)
set(HIL_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/hil)
install(EXPORT hilTargets NAMESPACE hil:: DESTINATION ${HIL_INSTALL_CMAKEDIR})
configure_package_config_file(hilConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/hilConfig.cmake
                              INSTALL_DESTINATION ${HIL_INSTALL_CMAKEDIR})
# 0.x: a minor version may change the wire (IDL) and the API.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/hilConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/hilConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/hilConfigVersion.cmake
        DESTINATION ${HIL_INSTALL_CMAKEDIR})
