darkslam_test(test_enhance
  SOURCES test_spec.cpp test_weights.cpp test_nn.cpp test_classical.cpp test_denoise.cpp test_oracle.cpp
          test_cli_enhance.cpp test_auto.cpp
  DEPS darkslam::enhance darkslam::io darkslam::sim opencv_imgcodecs nlohmann_json::nlohmann_json)
# The CLI tests run the darkslam executable.
add_dependencies(test_enhance darkslam)
