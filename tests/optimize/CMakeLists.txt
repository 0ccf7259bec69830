darkslam_test(test_optimize SOURCES test_pose_optimizer.cpp test_bundle_adjuster.cpp test_sim3_optimizer.cpp test_pose_graph.cpp DEPS darkslam::optimize)
