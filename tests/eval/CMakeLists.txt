darkslam_test(test_eval
  SOURCES test_oracle.cpp
  DEPS darkslam::eval nlohmann_json::nlohmann_json)
