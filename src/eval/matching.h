// The feature-matching experiment of the DarkSLAM paper (Table I): how many ORB matches between
// consecutive frames survive a fundamental-matrix RANSAC, per sequence and enhancer.
//
// For each frame pair (0, K), (K, 2K), ...: enhance both images, extract features, match
// descriptors (brute-force Hamming, mutual nearest neighbours), fit F with RANSAC (1 px, 0.99;
// fixed seed) and count the inliers. A pair with fewer than 8 matches, or no F, counts 0.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include "enhance/enhancer.h"
#include "feature/orb_extractor.h"
#include "io/dataset.h"

namespace darkslam::eval {

// The extractor under test, behind a small interface: the project's ORB extractor or OpenCV's.
class FeatureExtractor {
 public:
  virtual ~FeatureExtractor() = default;
  // Named in every result, e.g. "opencv-orb(n=1000, levels=8, scale=1.2, fast=20)".
  virtual std::string name() const = 0;
  // `gray` is CV_8UC1. Descriptors: one binary row (CV_8U) per keypoint.
  virtual void extract(const cv::Mat& gray, std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors) = 0;
};

// The project's ORB extractor (feature/orb_extractor.h), named with its full configuration.
std::unique_ptr<FeatureExtractor> make_darkslam_orb(const feature::OrbExtractorOptions& options = {});
// cv::ORB with ORB-SLAM's settings: 1000 features, 8 levels, scale 1.2, FAST threshold 20.
std::unique_ptr<FeatureExtractor> make_opencv_orb(int n_features = 1000);
// "darkslam" or "opencv" with n_features; Error for another name.
std::unique_ptr<FeatureExtractor> make_extractor(const std::string& name, int n_features = 1000);

struct MatchingOptions {
  size_t step = 1;                   // pairs (0, K), (K, 2K), ...
  double ransac_threshold_px = 1.0;  // fundamental-matrix RANSAC: inlier distance
  double ransac_confidence = 0.99;
  uint64_t seed = 1;                 // cv::setRNGSeed before every RANSAC
  size_t max_frames = 0;             // use only the first N frames; 0: all
  bool progress = true;              // progress line on stderr
};

struct PairMatches {
  size_t frame_a = 0, frame_b = 0;  // indices in the sequence
  size_t keypoints_a = 0, keypoints_b = 0;
  size_t matches = 0;  // mutual nearest neighbours
  size_t inliers = 0;  // consistent with the fitted F
};

struct MatchingResult {
  std::string sequence;
  std::string enhancer;   // canonical spec
  std::string extractor;  // FeatureExtractor::name()
  MatchingOptions options;
  std::vector<PairMatches> pairs;
  double mean_inliers() const;
  double mean_matches() const;
  double mean_keypoints() const;
};

// Inliers of F between two feature sets (the RANSAC part of the experiment).
PairMatches match_pair(const std::vector<cv::KeyPoint>& keypoints_a, const cv::Mat& descriptors_a,
                       const std::vector<cv::KeyPoint>& keypoints_b, const cv::Mat& descriptors_b,
                       const MatchingOptions& options);

// Runs the experiment on one sequence with one enhancer (reset first). Throws darkslam::Error
// for a sequence with fewer than two usable frames or an enhancer that returns no gray image.
MatchingResult run_matching(io::Dataset& dataset, enhance::Enhancer& enhancer, FeatureExtractor& extractor,
                            const MatchingOptions& options);

// Table I: one row per sequence, one column per enhancer (mean inliers), extractor named.
std::string format_matching_table(const std::vector<MatchingResult>& results);
nlohmann::ordered_json matching_json(const std::vector<MatchingResult>& results);

}  // namespace darkslam::eval
