// Refinement of the similarity between two keyframes of a loop (ORB-SLAM2's OptimizeSim3):
// the matched points stay fixed in their cameras' frames, S_1_2 moves to minimize the
// reprojection error of camera 2's points in image 1 and of camera 1's points in image 2.
// Huber loss, then correspondences above the chi-square threshold are dropped and a second
// pass runs without them.
#pragma once

#include <vector>

#include "common/sim3.h"
#include "common/types.h"
#include "optimize/reprojection_error.h"

namespace darkslam::optimize {

struct Sim3Match {
  Vec3 p1_c;  // point seen by camera 1, in its frame
  Vec3 p2_c;  // its match, in camera 2's frame
  Vec2 px1;   // undistorted keypoints observing them
  Vec2 px2;
  double inv_sigma2_1 = 1.0;  // 1 / sigma^2 of each keypoint's level
  double inv_sigma2_2 = 1.0;
};

struct Sim3OptimizerOptions {
  double chi2_threshold = 10.0;  // ORB-SLAM2's th2 for OptimizeSim3
  int iterations_first = 5;
  int iterations_second = 10;
};

struct Sim3OptimizerResult {
  int n_inliers = 0;
  std::vector<bool> outlier;  // per match
};

// Refines S_1_2 (p1_c = S_1_2 * p2_c) in place.
Sim3OptimizerResult optimize_sim3(Sim3& S_1_2, const std::vector<Sim3Match>& matches, const PinholeIntrinsics& K,
                                  const Sim3OptimizerOptions& options = {});

}  // namespace darkslam::optimize
