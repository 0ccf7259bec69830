// Synthetic descriptors and real frames for the place-recognition tests.
#pragma once

#include <cstdint>
#include <filesystem>
#include <random>
#include <vector>

#include <opencv2/core.hpp>

#include "feature/frame_features.h"

namespace darkslam::test {

// n uniformly random 32-byte descriptors, one per row.
cv::Mat random_rows(int n, std::mt19937_64& rng);
// A copy of a 32-byte descriptor with `bits` distinct bits flipped.
cv::Mat perturbed(const cv::Mat& row, int bits, std::mt19937_64& rng);

// Clusters of descriptors: `members` per centre, each `bits` bits away from its centre.
struct ClusteredSet {
  cv::Mat centres;               // one row per cluster
  cv::Mat descriptors;           // members, cluster by cluster
  std::vector<int> cluster_of;   // cluster of each descriptor row
};
ClusteredSet clustered(const cv::Mat& centres, int members, int bits, std::mt19937_64& rng);

// The vocabulary shipped with the repository (data/vocab/darkslam_k10_L5.dsv).
std::filesystem::path shipped_vocabulary();

// ORB features of frame `index` of ../shared/data/tum_fr1_rpy with the default extractor
// (1000 features), undistorted with the dataset's camera; empty when the shared data is absent.
feature::FrameFeatures rpy_features(size_t index);

}  // namespace darkslam::test
