// Bundle adjustment over keyframe poses and map points (ORB-SLAM2's LocalBundleAdjustment and
// GlobalBundleAdjustment): Huber loss, a first pass, then outliers (chi-square > 5.991 or behind
// the camera) are dropped and a second pass runs without them. Fixed keyframes anchor the gauge
// (and, for local BA, the boundary of the local window).
#pragma once

#include <atomic>
#include <cstdint>
#include <vector>

#include "common/types.h"
#include "optimize/reprojection_error.h"

namespace darkslam::optimize {

struct BAKeyframe {
  SE3 T_c_w;
  bool fixed = false;
};

struct BAPoint {
  Vec3 p_w;
};

struct BAObservation {
  size_t keyframe = 0;  // index into the keyframe vector
  size_t point = 0;     // index into the point vector
  Vec2 px;              // undistorted keypoint position
  double inv_sigma2 = 1.0;
};

// Ceres (the reference), or the Schur-complement Levenberg-Marquardt of
// schur_bundle_adjuster.h (the same problem and trust region; a fraction of Ceres' memory and
// time; Ceres is used beyond its kMaxPoses free poses).
enum class BaSolver { Ceres, Schur };

struct BAOptions {
  int iterations_first = 5;
  int iterations_second = 10;
  double chi2_threshold = 5.991;
  double huber_delta = 2.447;  // sqrt(5.991)
  bool second_pass = true;
  int threads = 1;  // Ceres only
  BaSolver solver = BaSolver::Ceres;
  // Schur only: its pose-point blocks (144 bytes per observation of a free pose) are kept from
  // the linearization to the solves while they fit in this (about 29k observations: every
  // local BA), else computed again in each solve, the same numbers 3-7% slower (80 keyframes,
  // 34k observations; docs/benchmarks.md): a global
  // BA's working set then grows with its points and its reduced system, not 144 bytes per
  // observation (issue 23's memory bound).
  size_t schur_max_stored_block_bytes = size_t{4} << 20;
  // When set and it becomes true (a new keyframe arrived), the solver stops early.
  const std::atomic<bool>* abort = nullptr;
};

struct BAResult {
  std::vector<bool> outlier;  // per observation, after the final pass
  int n_outliers = 0;
  double initial_rms_px = 0;  // RMS of the whitened residual over inliers
  double final_rms_px = 0;
  bool aborted = false;
};

// Whitened squared reprojection error of an observation (a chi-square value, 2 dof); behind the
// camera: 1e12 and behind = true. Both solvers classify outliers with it.
double reprojection_chi2(const BAKeyframe& kf, const BAPoint& pt, const BAObservation& ob, const PinholeIntrinsics& k,
                         bool& behind);
// RMS of the whitened residual over the observations neither flagged nor behind the camera.
double inlier_rms_px(const std::vector<BAKeyframe>& keyframes, const std::vector<BAPoint>& points,
                     const std::vector<BAObservation>& observations, const std::vector<bool>& outlier,
                     const PinholeIntrinsics& k);

// Refines the non-fixed poses and all points in place.
BAResult bundle_adjust(std::vector<BAKeyframe>& keyframes, std::vector<BAPoint>& points,
                       const std::vector<BAObservation>& observations, const PinholeIntrinsics& intrinsics,
                       const BAOptions& options = {});

}  // namespace darkslam::optimize
