darkslam_test(test_view
  SOURCES test_view.cpp
  DEPS darkslam::view darkslam::io nlohmann_json::nlohmann_json)
add_dependencies(test_view darkslam)
# Headless Chromium beside a SLAM run loads both cores: alone, so that it neither slows other
# tests (live sources, threaded mapping) nor is slowed by them.
darkslam_test(test_view_browser
  SOURCES test_view_browser.cpp background.cpp
  DEPS darkslam::view darkslam::io nlohmann_json::nlohmann_json opencv_imgcodecs
  TIMEOUT 600 SERIAL)
add_dependencies(test_view_browser darkslam)
