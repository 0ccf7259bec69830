darkslam_test(test_slam
  SOURCES test_map.cpp test_pipeline.cpp test_run_cli.cpp
  DEPS darkslam::slam darkslam::eval nlohmann_json::nlohmann_json
  TIMEOUT 600)
