darkslam_test(test_common SOURCES test_stats.cpp test_se3.cpp test_lookahead.cpp DEPS darkslam::common)
