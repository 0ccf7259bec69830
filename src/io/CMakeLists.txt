find_package(ZLIB REQUIRED)
darkslam_module(io
  SOURCES atomic_file.cpp binary.cpp text.cpp trajectory.cpp state_log.cpp settings.cpp option_table.cpp
          dataset.cpp dataset_tum.cpp dataset_euroc.cpp dataset_kitti.cpp dataset_folder.cpp
          dataset_video.cpp dataset_live.cpp dataset_writer.cpp
  DEPS darkslam::common opencv_core opencv_imgcodecs opencv_imgproc opencv_videoio yaml-cpp ZLIB::ZLIB)

# ROS 1 bags (io/bag.h), when rosbag_storage is found: compiled as C++17 in an object library of
# their own (ROS 1's message headers are not C++20) and linked into darkslam_io.
if(DARKSLAM_WITH_BAG)
  darkslam_find_rosbag()
endif()
if(TARGET darkslam_ros1_bag)
  add_library(darkslam_io_bag OBJECT bag_file.cpp dataset_bag.cpp bag_poses.cpp bag_writer.cpp)
  set_target_properties(darkslam_io_bag PROPERTIES CXX_STANDARD 17)
  target_include_directories(darkslam_io_bag PRIVATE "${PROJECT_SOURCE_DIR}/src")
  target_link_libraries(darkslam_io_bag PRIVATE darkslam::common opencv_core opencv_imgcodecs opencv_imgproc
                                                Eigen3::Eigen fmt::fmt darkslam_ros1_bag)
  darkslam_target_flags(darkslam_io_bag)
  target_sources(darkslam_io PRIVATE $<TARGET_OBJECTS:darkslam_io_bag>)
  # PRIVATE: the ROS include folders and the definition (dataset.cpp's) stay out of the modules
  # above; a static library's private link libraries still reach the executables.
  target_link_libraries(darkslam_io PRIVATE darkslam_ros1_bag)
  target_compile_definitions(darkslam_io PRIVATE DARKSLAM_HAVE_BAG)
endif()
