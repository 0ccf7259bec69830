darkslam_test(test_cli SOURCES test_cli.cpp DEPS darkslam::common)
add_dependencies(test_cli darkslam)
