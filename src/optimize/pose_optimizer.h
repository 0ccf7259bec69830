// Motion-only bundle adjustment of one camera against fixed map points (ORB-SLAM2's
// PoseOptimization): four rounds of Levenberg-Marquardt with a Huber loss; after each round the
// observations are re-classified by their chi-square error (2 dof, 95%: 5.991) and outliers
// are left out of the next round. optimize_pose solves the 6x6 normal equations itself with
// Ceres' trust region and stopping rules (optimize/trust_region.h); optimize_pose_ceres builds
// the same problem for Ceres (DENSE_QR), the reference it is tested and benchmarked against.
#pragma once

#include <vector>

#include "common/types.h"
#include "optimize/reprojection_error.h"

namespace darkslam::optimize {

struct PoseObservation {
  Vec3 p_w;             // fixed map point
  Vec2 px;              // undistorted keypoint position
  double inv_sigma2;    // 1 / sigma^2 of the keypoint's scale level
};

struct PoseOptimizerOptions {
  int rounds = 4;
  int iterations_per_round = 10;
  double chi2_threshold = 5.991;
  double huber_delta = 2.447;  // sqrt(5.991)
};

struct PoseOptimizerResult {
  int n_inliers = 0;
  std::vector<bool> outlier;  // per observation
};

// Refines T_c_w in place. Observations behind the camera count as outliers.
PoseOptimizerResult optimize_pose(SE3& T_c_w, const std::vector<PoseObservation>& observations,
                                  const PinholeIntrinsics& intrinsics, const PoseOptimizerOptions& options = {});
PoseOptimizerResult optimize_pose_ceres(SE3& T_c_w, const std::vector<PoseObservation>& observations,
                                        const PinholeIntrinsics& intrinsics, const PoseOptimizerOptions& options = {});

}  // namespace darkslam::optimize
