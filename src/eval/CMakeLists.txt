set(EVAL_DEPS darkslam::common darkslam::io nlohmann_json::nlohmann_json opencv_core opencv_features2d opencv_calib3d)
# The matching experiment codes against enhance/enhancer.h; the implementations link in once the
# enhance module is there.
if(TARGET darkslam_enhance)
  list(APPEND EVAL_DEPS darkslam::enhance)
endif()
darkslam_module(eval
  SOURCES association.cpp alignment.cpp metrics.cpp correct_rate.cpp evaluate.cpp report.cpp plot.cpp matching.cpp tracking_states.cpp
  DEPS ${EVAL_DEPS})
