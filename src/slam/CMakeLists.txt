darkslam_module(slam
  SOURCES options.cpp initializer.cpp map_search.cpp local_mapping.cpp tracking.cpp motion_bound.cpp relocalizer.cpp place_recognition.cpp
          loop_detector.cpp essential_graph.cpp global_ba.cpp loop_closing.cpp map_merging.cpp frame_match_log.cpp system.cpp
  DEPS darkslam::map darkslam::place darkslam::optimize darkslam::feature darkslam::geometry darkslam::io spdlog::spdlog Threads::Threads)
# The installed vocabulary (see install() in the top-level CMakeLists.txt).
target_compile_definitions(darkslam_slam PRIVATE
  DARKSLAM_INSTALL_VOCAB_DIR="${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DATADIR}/darkslam/vocab")
