darkslam_test(test_view
  SOURCES test_view.cpp test_view_browser.cpp background.cpp
  DEPS darkslam::view darkslam::io nlohmann_json::nlohmann_json opencv_imgcodecs
  TIMEOUT 600)
add_dependencies(test_view darkslam)
