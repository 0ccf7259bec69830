darkslam_test(test_feature
  SOURCES feature_test_data.cpp test_orb_extractor.cpp test_quadtree.cpp
  DEPS darkslam::feature opencv_imgcodecs opencv_imgproc)
