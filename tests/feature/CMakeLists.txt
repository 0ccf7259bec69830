darkslam_test(test_feature
  SOURCES feature_test_data.cpp synthetic_features.cpp test_orb_extractor.cpp test_quadtree.cpp
          test_frame_features.cpp test_matcher.cpp test_cmd_features.cpp
  DEPS darkslam::feature opencv_imgcodecs opencv_imgproc nlohmann_json::nlohmann_json)
