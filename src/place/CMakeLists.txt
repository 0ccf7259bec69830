# Place recognition: the bag-of-words vocabulary tree and the keyframe database.
darkslam_module(place
  SOURCES bow.cpp vocabulary.cpp vocabulary_train.cpp vocabulary_file.cpp keyframe_database.cpp
  DEPS darkslam::common darkslam::io darkslam::feature opencv_core TBB::tbb)
