# libdarkslam.so: the public C++ API (include/darkslam/darkslam.h) with every module linked in
# and their symbols hidden (-Wl,--exclude-libs,ALL): users see only the darkslam:: API, and
# need only OpenCV's core and Eigen for its header.
add_library(darkslam_shared SHARED darkslam.cpp)
target_include_directories(darkslam_shared PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(darkslam_shared
  PUBLIC opencv_core Eigen3::Eigen
  PRIVATE darkslam::pipeline darkslam::eval)
target_link_options(darkslam_shared PRIVATE -Wl,--exclude-libs,ALL -Wl,--no-undefined)
target_compile_definitions(darkslam_shared PRIVATE DARKSLAM_VERSION="${PROJECT_VERSION}")
set_target_properties(darkslam_shared PROPERTIES
  OUTPUT_NAME darkslam EXPORT_NAME darkslam
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  LIBRARY_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/lib")
target_compile_features(darkslam_shared INTERFACE cxx_std_17)
darkslam_target_flags(darkslam_shared)
add_library(DarkSLAM::darkslam ALIAS darkslam_shared)
