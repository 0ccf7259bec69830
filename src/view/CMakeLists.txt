# The web viewer (`darkslam run --view`, `darkslam view`): an HTTP server (cpp-httplib) that
# serves the page in data/viewer/ with three.js from Debian's libjs-three, the state of a live
# or a finished run, and headless Chromium for pictures of it.
darkslam_module(view
  SOURCES background_thread.cpp view_state.cpp server.cpp state_json.cpp live_view.cpp run_folder.cpp browser.cpp
  DEPS darkslam::pipeline darkslam::eval darkslam::map darkslam::io darkslam::common PkgConfig::HTTPLIB
       nlohmann_json::nlohmann_json spdlog::spdlog opencv_imgcodecs)
target_compile_definitions(darkslam_view PRIVATE
  DARKSLAM_INSTALL_VIEWER_DIR="${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DATADIR}/darkslam/viewer")
