darkslam_test(test_io
  SOURCES test_text.cpp test_trajectory.cpp test_settings.cpp test_datasets.cpp test_atomic.cpp
          test_dark_benchmark.cpp test_live.cpp
  DEPS darkslam::io opencv_imgcodecs opencv_videoio
  TIMEOUT 900)
