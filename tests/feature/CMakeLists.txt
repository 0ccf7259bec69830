darkslam_test(test_feature
  SOURCES feature_test_data.cpp synthetic_features.cpp test_orb_extractor.cpp test_quadtree.cpp
          test_frame_features.cpp test_matcher.cpp
  DEPS darkslam::feature opencv_imgcodecs opencv_imgproc)
