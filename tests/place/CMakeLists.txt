darkslam_test(test_place
  SOURCES place_test_data.cpp test_bow.cpp test_vocabulary.cpp test_vocabulary_file.cpp test_keyframe_database.cpp
          test_place_real.cpp test_vocab_cli.cpp
  DEPS darkslam::place darkslam::feature darkslam::io opencv_imgcodecs opencv_calib3d)
# The CLI tests run build/bin/darkslam.
add_dependencies(test_place darkslam)
