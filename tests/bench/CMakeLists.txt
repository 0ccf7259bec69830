darkslam_test(test_bench
  SOURCES test_process_pool.cpp test_suite.cpp test_report.cpp test_runner.cpp test_bench_cli.cpp test_bench_cluster.cpp
  DEPS darkslam::bench nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs
  TIMEOUT 400)
# The CLI tests (and the smoke suite) run the executable.
add_dependencies(test_bench darkslam)
