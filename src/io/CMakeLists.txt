find_package(ZLIB REQUIRED)
darkslam_module(io
  SOURCES atomic_file.cpp binary.cpp text.cpp trajectory.cpp state_log.cpp settings.cpp
          dataset.cpp dataset_tum.cpp dataset_euroc.cpp dataset_kitti.cpp dataset_folder.cpp
          dataset_video.cpp dataset_live.cpp dataset_writer.cpp
  DEPS darkslam::common opencv_core opencv_imgcodecs opencv_imgproc opencv_videoio yaml-cpp ZLIB::ZLIB)
