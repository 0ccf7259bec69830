darkslam_test(test_optimize SOURCES test_pose_optimizer.cpp test_bundle_adjuster.cpp DEPS darkslam::optimize)
