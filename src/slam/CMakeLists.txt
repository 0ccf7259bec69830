darkslam_module(slam
  SOURCES options.cpp initializer.cpp map_search.cpp local_mapping.cpp tracking.cpp motion_bound.cpp relocalizer.cpp place_recognition.cpp
          loop_detector.cpp essential_graph.cpp global_ba.cpp loop_closing.cpp map_merging.cpp system.cpp
  DEPS darkslam::map darkslam::place darkslam::optimize darkslam::feature darkslam::geometry darkslam::io spdlog::spdlog Threads::Threads)
