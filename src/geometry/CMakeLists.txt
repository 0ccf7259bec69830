darkslam_module(geometry
  SOURCES camera.cpp
  DEPS darkslam::common darkslam::io)
