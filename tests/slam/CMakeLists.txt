darkslam_test(test_slam
  SOURCES test_map.cpp test_pipeline.cpp test_run_cli.cpp test_loop_closing.cpp test_map_merging.cpp test_motion_bound.cpp test_relocalization.cpp test_worker.cpp
  DEPS darkslam::slam darkslam::eval darkslam::sim nlohmann_json::nlohmann_json
  TIMEOUT 600)
