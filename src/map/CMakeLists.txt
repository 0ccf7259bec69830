darkslam_module(map
  SOURCES map_point.cpp keyframe.cpp map.cpp
  DEPS darkslam::common darkslam::feature darkslam::place darkslam::geometry)
