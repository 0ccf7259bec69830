darkslam_test(test_io
  SOURCES test_text.cpp test_trajectory.cpp test_settings.cpp test_datasets.cpp test_atomic.cpp
          test_dark_benchmark.cpp test_live.cpp
  DEPS darkslam::io opencv_imgcodecs opencv_videoio
  TIMEOUT 900)

# ROS 1 bags (io/bag.h), when built with rosbag_storage: the fixtures write bags with the same
# library (C++17, as the readers).
if(TARGET darkslam_ros1_bag)
  add_library(darkslam_bag_fixtures STATIC bag_fixtures.cpp)
  set_target_properties(darkslam_bag_fixtures PROPERTIES CXX_STANDARD 17)
  target_link_libraries(darkslam_bag_fixtures PRIVATE darkslam_ros1_bag)
  darkslam_target_flags(darkslam_bag_fixtures)
  darkslam_test(test_bag
    SOURCES test_bag.cpp
    DEPS darkslam::io darkslam_bag_fixtures opencv_imgcodecs
    TIMEOUT 900)
endif()
