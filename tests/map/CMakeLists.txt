darkslam_test(test_map
  SOURCES test_map_io.cpp test_map_cli.cpp
  DEPS darkslam::map darkslam::place darkslam::io darkslam::eval nlohmann_json::nlohmann_json)
# The CLI tests run build/bin/darkslam.
add_dependencies(test_map darkslam)
