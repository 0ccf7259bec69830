// Bundle adjustment without Ceres: Levenberg-Marquardt on the Schur complement of the points
// (the reduced camera system, dense), with the residual, Huber loss, quaternion update, Jacobi
// scaling, trust region and stopping rules of the Ceres problem in bundle_adjuster.cpp (Ceres'
// function tolerance included: iterating past it moves the points whose depth the views barely
// fix along their rays, which tracking then pays for). On real local BAs it ends at Ceres' cost
// and outliers (docs/benchmarks.md, "Bundle adjustment without Ceres"). Its working
// set is about 150 bytes per observation (the pose-point blocks, up to BAOptions::schur_max_stored_block_bytes
// of them; a larger problem, a global BA, computes them again where they are used, the same numbers)
// and one dense reduced system, where Ceres' problem takes about 1 KB per observation; there is
// no allocation per residual, and it is 4-5x faster. For problems of at most kMaxPoses free poses
// (the dense reduced system). The default (DarkSLAM.ba.solver: schur).
#pragma once

#include "optimize/bundle_adjuster.h"

namespace darkslam::optimize {

struct SchurBaLimits {
  static constexpr size_t kMaxPoses = 300;  // 1800 x 1800 reduced system: 26 MB, about 1 s per solve
};

// Same contract as bundle_adjust (Ceres). Throws std::invalid_argument beyond kMaxPoses free
// poses; bundle_adjust falls back to Ceres there.
BAResult schur_bundle_adjust(std::vector<BAKeyframe>& keyframes, std::vector<BAPoint>& points,
                             const std::vector<BAObservation>& observations, const PinholeIntrinsics& intrinsics,
                             const BAOptions& options = {});

}  // namespace darkslam::optimize
