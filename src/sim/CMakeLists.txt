darkslam_module(sim
  SOURCES random.cpp sensor_model.cpp motion_blur.cpp simulator.cpp
          texture.cpp scene.cpp camera_path.cpp renderer.cpp render_dataset.cpp
  DEPS darkslam::common darkslam::io darkslam::geometry opencv_core opencv_imgproc opencv_video TBB::tbb spdlog::spdlog)
