darkslam_module(eval
  SOURCES association.cpp alignment.cpp metrics.cpp correct_rate.cpp evaluate.cpp evaluate_files.cpp report.cpp plot.cpp matching.cpp
          tracking_states.cpp
  DEPS darkslam::common darkslam::io darkslam::enhance darkslam::feature nlohmann_json::nlohmann_json
       opencv_core opencv_features2d opencv_calib3d)
