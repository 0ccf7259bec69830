# darkslam_ros, the ROS 1 node (built when cmake/ros1.cmake finds roscpp, cv_bridge,
# image_transport, tf2_ros and the message headers; scripts/install-deps --ros). C++17: ROS 1's
# message headers are not C++20. It uses only the public API (libdarkslam.so).
add_executable(darkslam_ros darkslam_ros.cpp)
set_target_properties(darkslam_ros PROPERTIES CXX_STANDARD 17 RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")
target_link_libraries(darkslam_ros PRIVATE DarkSLAM::darkslam darkslam_ros1_node_deps opencv_core)
darkslam_target_flags(darkslam_ros)
install(TARGETS darkslam_ros RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
