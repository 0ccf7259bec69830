darkslam_module(optimize
  SOURCES pose_optimizer.cpp bundle_adjuster.cpp schur_bundle_adjuster.cpp sim3_optimizer.cpp pose_graph.cpp
  DEPS darkslam::common Ceres::ceres)
