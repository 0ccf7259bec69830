darkslam_module(optimize
  SOURCES pose_optimizer.cpp bundle_adjuster.cpp
  DEPS darkslam::common Ceres::ceres)
