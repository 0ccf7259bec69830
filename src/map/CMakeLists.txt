darkslam_module(map
  SOURCES map_point.cpp keyframe.cpp map.cpp map_io.cpp map_view.cpp
  DEPS darkslam::common darkslam::io darkslam::feature darkslam::place darkslam::geometry)
