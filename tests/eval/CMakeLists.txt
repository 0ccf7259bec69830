darkslam_test(test_eval
  SOURCES test_oracle.cpp test_alignment.cpp test_association.cpp test_correct_rate.cpp test_eval_cli.cpp test_matching.cpp
  DEPS darkslam::eval nlohmann_json::nlohmann_json opencv_imgcodecs opencv_imgproc opencv_features2d)
# The CLI tests run the executable.
add_dependencies(test_eval darkslam)
