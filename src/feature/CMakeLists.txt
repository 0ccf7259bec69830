darkslam_module(feature
  SOURCES scale_levels.cpp orb_descriptor.cpp quadtree.cpp orb_extractor.cpp frame_features.cpp
          matcher.cpp matcher_pairs.cpp
  DEPS darkslam::common darkslam::io darkslam::geometry opencv_core opencv_imgproc opencv_features2d)
