// Monocular two-view initialization (Mur-Artal et al. 2015, Sec. IV): a homography and a
// fundamental matrix are estimated in parallel by RANSAC on the same minimal sets, scored by
// symmetric transfer error with chi-square gates, and the model is chosen by the score ratio
// R_H = S_H / (S_H + S_F). Motion is recovered from the chosen model and accepted only with
// enough well-triangulated points, enough parallax and a clear winner among the hypotheses.
// When it fails, `failure` says why — the usual complaint about monocular ORB-SLAM is that it
// silently never initializes.
#pragma once

#include <cstdint>
#include <optional>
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
  double homography_ambiguity_ratio = 0.75;  // the same for H's up to 8 decompositions
  int min_matches = 100;
  // A triangulated point is good when it reprojects within this many sigmas in both views
  // (ORB-SLAM's CheckRT: squared error below 4 sigma^2) ...
  double check_error_sigmas = 2.0;
  // ... and its rays' angle has a cosine below this (ORB-SLAM's 0.99998, 0.36 deg): above it a
  // point is at infinity for the depth checks and gives no parallax.
  double infinite_parallax_cos = 0.99998;
  uint64_t seed = 0;                // RANSAC sampling (fixed for reproducibility)
};

enum class TwoViewModel { Homography, Fundamental };

// One motion hypothesis with its triangulation (check_motion's output).
struct MotionCandidate {
  SE3 T_c2_c1;                     // |t| = 1
  std::vector<Vec3> points_c1;     // per correspondence
  std::vector<bool> good;          // per correspondence: in front, reprojects within 2 sigma, has parallax
  int n_good = 0;
  double parallax_deg = 0.0;
};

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
  // When the failure is an ambiguity (two motions explain the matches about as well, the
  // homography's two-fold decomposition on a plane): every hypothesis, best first, so that a
  // third view can choose (resolve_with_third_view).
  std::vector<MotionCandidate> ambiguous;
  // The rotation-only model x2 ~ K R K^-1 x1 (the infinite homography), fitted on the same
  // samples and scored with the homography's gates. rotation_only: the reconstruction failed
  // and the rotation explains at least min_good_fraction of the chosen model's inliers, so at
  // most the rest could show parallax above the noise: a pure rotation (no baseline yet).
  bool rotation_only = false;
  Mat33 R_c2_c1_rotation = Mat33::Identity();
  int rotation_inliers = 0;
  int model_inliers = 0;  // inliers of the chosen model (H or F)
};

// The rotation R minimizing sum |b2_i - R b1_i|^2 over unit bearings (Kabsch / Horn); needs
// two non-parallel bearings.
Mat33 rotation_from_bearings(const std::vector<Vec3>& b1, const std::vector<Vec3>& b2);

// Chooses among ambiguous two-view candidates with a third view. px3[i]: where correspondence i
// (of the two-view input) is seen in the third image, or nullopt. Each candidate's good points
// (with planar: the homography's candidates, moved onto the plane fitted to them) are registered
// to the third view by PnP (RANSAC, then refined on the inliers); the true motion's
// structure explains the third view, the wrong one's does not unless the camera moved along the
// same direction (then the ambiguity is real and stays). Chosen: the candidate with the most
// registered points, when they are at least min_good_fraction of its points the third view sees
// and the runner-up has fewer than 75% of them.
struct ThirdViewResult {
  bool ok = false;
  std::string failure;
  int best = -1;                    // index into the candidates
  SE3 T_c3_c1;                      // the third camera in the best candidate's frame and scale
  std::vector<int> inliers;         // per candidate: good points the third view reprojects within the gate
  std::vector<bool> inlier;         // per correspondence, for the best candidate
};
ThirdViewResult resolve_with_third_view(const std::vector<MotionCandidate>& candidates,
                                        const std::vector<std::optional<Vec2>>& px3, const Mat33& K,
                                        bool planar, const TwoViewOptions& options = {});

// px1[i] <-> px2[i] are undistorted pixel coordinates; K the intrinsics.
TwoViewResult reconstruct_two_view(const std::vector<Vec2>& px1, const std::vector<Vec2>& px2, const Mat33& K,
                                   const TwoViewOptions& options = {});

// Building blocks, exposed for tests and for other solvers.
// Normalized DLT homography x2 ~ H x1 from >= 4 correspondences.
Mat33 homography_dlt(const std::vector<Vec2>& p1, const std::vector<Vec2>& p2);
// Normalized 8-point fundamental matrix x2^T F x1 = 0 from >= 8 correspondences (rank 2 enforced).
Mat33 fundamental_8point(const std::vector<Vec2>& p1, const std::vector<Vec2>& p2);

}  // namespace darkslam::geometry
