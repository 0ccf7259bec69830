// Monocular two-view initialization (Mur-Artal et al. 2015, Sec. IV): a homography and a
// fundamental matrix are estimated in parallel by RANSAC on the same minimal sets, scored by
// symmetric transfer error with chi-square gates, and the model is chosen by the score ratio
// R_H = S_H / (S_H + S_F). Motion is recovered from the chosen model and accepted only with
// enough well-triangulated points, enough parallax and a clear winner among the hypotheses.
// When it fails, `failure` says why — the usual complaint about monocular ORB-SLAM is that it
// silently never initializes.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/types.h"

namespace darkslam::geometry {

struct TwoViewOptions {
  int ransac_iterations = 200;
  double sigma_px = 1.0;            // measurement noise (pixels, level 0)
  // At least min_triangulated good points need min_parallax_deg of parallax (ORB-SLAM2's rule:
  // the 50th largest parallax). The median over all points asked for more than the map needs:
  // a forward-moving camera sees mostly distant points, and their low parallax kept KITTI from
  // initializing (docs/benchmarks.md, "One front end for every light level").
  double min_parallax_deg = 1.0;
  int min_triangulated = 50;        // good points needed
  double min_good_fraction = 0.9;   // of the chosen model's inliers
  // Choose H when R_H exceeds this. The paper says 0.45; ORB-SLAM2's code uses 0.40, which
  // accounts for F scoring higher than H on the same data (1-dof vs 2-dof gate).
  double homography_ratio = 0.40;
  double ambiguity_ratio = 0.7;     // second-best hypothesis must have fewer than this of the best
  int min_matches = 100;
  uint64_t seed = 0;                // RANSAC sampling (fixed for reproducibility)
};

enum class TwoViewModel { Homography, Fundamental };

struct TwoViewResult {
  bool ok = false;
  std::string failure;           // why not, when !ok
  TwoViewModel model = TwoViewModel::Fundamental;
  double score_ratio_h = 0.0;    // R_H
  SE3 T_c2_c1;                   // second camera from first; |t| = 1
  std::vector<Vec3> points_c1;   // per correspondence, in the first camera frame
  std::vector<bool> triangulated;  // per correspondence: passed every check
  int n_triangulated = 0;
  double parallax_deg = 0.0;     // parallax of the min_triangulated-th best triangulated point
};

// px1[i] <-> px2[i] are undistorted pixel coordinates; K the intrinsics.
TwoViewResult reconstruct_two_view(const std::vector<Vec2>& px1, const std::vector<Vec2>& px2, const Mat33& K,
                                   const TwoViewOptions& options = {});

// Building blocks, exposed for tests and for other solvers.
// Normalized DLT homography x2 ~ H x1 from >= 4 correspondences.
Mat33 homography_dlt(const std::vector<Vec2>& p1, const std::vector<Vec2>& p2);
// Normalized 8-point fundamental matrix x2^T F x1 = 0 from >= 8 correspondences (rank 2 enforced).
Mat33 fundamental_8point(const std::vector<Vec2>& p1, const std::vector<Vec2>& p2);

}  // namespace darkslam::geometry
