// Synthetic keypoints and descriptors with known correspondences for the matcher tests.
#pragma once

#include <random>
#include <vector>

#include <opencv2/core.hpp>

#include "feature/frame_features.h"

namespace darkslam::test {

// Uniformly random 32-byte descriptors, one per row.
cv::Mat random_descriptors(int n, std::mt19937& rng);
// A copy of row `row` of `d` with `bits` distinct bits flipped.
cv::Mat flip_bits(const cv::Mat& d, int row, int bits, std::mt19937& rng);

// FrameFeatures over a 640x480 undistorted image from keypoints and descriptors.
feature::FrameFeatures make_features(std::vector<cv::KeyPoint> keypoints, cv::Mat descriptors);

inline cv::KeyPoint keypoint(double x, double y, int octave, float angle = 0.0f) {
  return cv::KeyPoint(cv::Point2f(static_cast<float>(x), static_cast<float>(y)), 31.0f, angle, 30.0f, octave);
}

}  // namespace darkslam::test
