darkslam_module(geometry
  SOURCES camera.cpp sim3_solver.cpp triangulation.cpp two_view.cpp two_view_degenerate.cpp
  DEPS darkslam::common darkslam::io opencv_core opencv_calib3d TBB::tbb)
