// OpenCV's pose output (solvePnP's Rodrigues vector and translation) as our SE3.
#pragma once

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "common/types.h"

namespace darkslam::geometry {

// T_c_w from solvePnP's rvec and tvec (the object frame into the camera).
inline SE3 se3_from_rvec_tvec(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat Rcv;
  cv::Rodrigues(rvec, Rcv);
  Mat33 R;
  Vec3 t;
  cv::cv2eigen(Rcv, R);
  cv::cv2eigen(tvec, t);
  return SE3(R, t);
}

}  // namespace darkslam::geometry
