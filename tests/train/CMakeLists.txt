# The trainer's tests (built with train/, only when libtorch is found).
darkslam_test(test_train
  SOURCES test_train.cpp
  DEPS darkslam_train darkslam::enhance darkslam::io opencv_imgcodecs)
add_dependencies(test_train darkslam darkslam-train-enhancer)
