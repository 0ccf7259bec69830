darkslam_test(test_common SOURCES test_stats.cpp test_se3.cpp DEPS darkslam::common)
