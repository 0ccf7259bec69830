// Similarity between two keyframes from matched 3D points (loop closing, Mur-Artal & Tardos
// 2017 Sec. VII / Strasdat et al. 2010): the closed-form least-squares similarity of Umeyama
// ("Least-squares estimation of transformation parameters between two point patterns", PAMI
// 1991; Horn's 1987 solution with a scale) inside RANSAC. A hypothesis from three random
// correspondences is scored, as ORB-SLAM2's Sim3Solver, by reprojecting every point into the
// other keyframe's image with S_1_2 and S_2_1; a correspondence is an inlier when both squared
// pixel errors are below its thresholds.
#pragma once

#include <cstdint>
#include <vector>

#include "common/sim3.h"
#include "common/types.h"

namespace darkslam::geometry {

struct Sim3Correspondence {
  Vec3 p1_c;  // the point in camera 1's frame (the map point keyframe 1 sees)
  Vec3 p2_c;  // its match in camera 2's frame
  Vec2 px1;   // the keypoint observing it in image 1 (undistorted pixels)
  Vec2 px2;
  double max_err2_1 = 9.21;  // squared pixel threshold in image 1 (ORB-SLAM2: 9.21 sigma^2)
  double max_err2_2 = 9.21;
};

struct Sim3RansacOptions {
  int max_iterations = 300;  // ORB-SLAM2's loop closing: probability 0.99, 20 inliers, 300
  int min_inliers = 20;
  double probability = 0.99;
  uint64_t seed = 0;
};

struct Sim3RansacResult {
  bool ok = false;      // n_inliers >= min_inliers
  Sim3 S_1_2;           // p1_c = S_1_2 * p2_c
  std::vector<bool> inlier;
  int n_inliers = 0;
  int iterations = 0;
};

// Least-squares similarity p1 ≈ S_1_2 * p2 (Umeyama 1991, via Eigen::umeyama) of >= 3 points.
// False for fewer points or a degenerate (collinear, coincident) configuration.
bool align_sim3(const std::vector<Vec3>& p1, const std::vector<Vec3>& p2, Sim3& S_1_2);

// Whether a correspondence fits S_1_2 in both images (camera intrinsics K).
bool sim3_inlier(const Sim3Correspondence& c, const Sim3& S_1_2, const Sim3& S_2_1, const Mat33& K);

// RANSAC over the correspondences; the best hypothesis is refitted on all its inliers (kept
// when that does not lose inliers). Deterministic for a given seed.
Sim3RansacResult ransac_sim3(const std::vector<Sim3Correspondence>& correspondences, const Mat33& K,
                             const Sim3RansacOptions& options = {});

}  // namespace darkslam::geometry
