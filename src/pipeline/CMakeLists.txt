# The run pipeline shared by `darkslam run` and the library: frame sources, the per-frame
# front end, offline pacing, the recorder of outputs, and the run driver.
darkslam_module(pipeline
  SOURCES frame_source.cpp frontend.cpp pacer.cpp recorder.cpp stepper.cpp runner.cpp
  DEPS darkslam::slam darkslam::enhance darkslam::io darkslam::common nlohmann_json::nlohmann_json spdlog::spdlog)
