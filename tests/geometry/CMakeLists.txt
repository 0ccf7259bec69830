darkslam_test(test_geometry SOURCES test_camera.cpp test_sim3_solver.cpp test_two_view.cpp DEPS darkslam::geometry)
