#include "synthetic_features.h"

#include <algorithm>
#include <numeric>

namespace darkslam::test {

cv::Mat random_descriptors(int n, std::mt19937& rng) {
  cv::Mat d(n, 32, CV_8U);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < 32; ++c) d.at<uint8_t>(r, c) = static_cast<uint8_t>(byte(rng));
  }
  return d;
}

cv::Mat flip_bits(const cv::Mat& d, int row, int bits, std::mt19937& rng) {
  cv::Mat out = d.row(row).clone();
  std::vector<int> order(256);
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  for (int k = 0; k < bits; ++k) out.at<uint8_t>(0, order[k] / 8) ^= static_cast<uint8_t>(1u << (order[k] % 8));
  return out;
}

feature::FrameFeatures make_features(std::vector<cv::KeyPoint> keypoints, cv::Mat descriptors) {
  return feature::FrameFeatures::build_undistorted(std::move(keypoints), std::move(descriptors),
                                                   feature::ScaleLevels(8, 1.2), {0, 640, 0, 480});
}

}  // namespace darkslam::test
