# `cmake --install build --prefix PREFIX`: the darkslam CLI, libdarkslam.so with its header,
# the vocabulary, and a CMake package so that find_package(DarkSLAM) works from PREFIX.
include(CMakePackageConfigHelpers)

install(TARGETS darkslam RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS darkslam_shared EXPORT DarkSLAMTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES include/darkslam/darkslam.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/darkslam)
install(FILES data/vocab/darkslam_k10_L5.dsv DESTINATION ${CMAKE_INSTALL_DATADIR}/darkslam/vocab)
install(DIRECTORY data/viewer/ DESTINATION ${CMAKE_INSTALL_DATADIR}/darkslam/viewer)
install(DIRECTORY data/models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/darkslam/models
        FILES_MATCHING PATTERN "*.json" PATTERN "*.f32.bin")

set(DARKSLAM_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/DarkSLAM)
install(EXPORT DarkSLAMTargets NAMESPACE DarkSLAM:: DESTINATION ${DARKSLAM_CMAKE_DIR})
configure_package_config_file(cmake/DarkSLAMConfig.cmake.in "${PROJECT_BINARY_DIR}/DarkSLAMConfig.cmake"
                              INSTALL_DESTINATION ${DARKSLAM_CMAKE_DIR})
write_basic_package_version_file("${PROJECT_BINARY_DIR}/DarkSLAMConfigVersion.cmake"
                                 COMPATIBILITY SameMinorVersion)
install(FILES "${PROJECT_BINARY_DIR}/DarkSLAMConfig.cmake" "${PROJECT_BINARY_DIR}/DarkSLAMConfigVersion.cmake"
        DESTINATION ${DARKSLAM_CMAKE_DIR})
