darkslam_module(eval
  SOURCES association.cpp alignment.cpp metrics.cpp correct_rate.cpp evaluate.cpp report.cpp plot.cpp
  DEPS darkslam::common darkslam::io nlohmann_json::nlohmann_json)
