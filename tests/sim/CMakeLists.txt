darkslam_test(test_sim
  SOURCES test_random.cpp test_sensor_model.cpp test_motion_blur.cpp test_simulate_cli.cpp test_render.cpp
  DEPS darkslam::sim darkslam::io opencv_imgcodecs opencv_imgproc opencv_features2d opencv_calib3d)
# The CLI tests run build/bin/darkslam.
add_dependencies(test_sim darkslam)
