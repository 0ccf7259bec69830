darkslam_test(test_geometry SOURCES test_camera.cpp DEPS darkslam::geometry)
