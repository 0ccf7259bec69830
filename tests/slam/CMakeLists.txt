darkslam_test(test_slam
  SOURCES test_map.cpp test_pipeline.cpp test_run_cli.cpp test_loop_closing.cpp test_map_merging.cpp test_motion_bound.cpp test_relocalization.cpp test_worker.cpp test_frame_match_log.cpp test_options.cpp
  DEPS darkslam::slam darkslam::eval darkslam::sim nlohmann_json::nlohmann_json
  TIMEOUT 600)

# Threaded runs that need both cores to themselves: they run alone under ctest -j.
darkslam_test(test_slam_threaded
  SOURCES test_threaded_runs.cpp
  DEPS darkslam::slam nlohmann_json::nlohmann_json
  SERIAL)
