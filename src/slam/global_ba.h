// Global bundle adjustment after a loop closure (ORB-SLAM2's RunGlobalBundleAdjustment), in
// three steps so that only the first and the last hold the map mutex:
//   snapshot()  copies every keyframe pose, point and observation (map locked);
//   solve()     runs Ceres on the copy (no lock; stops early when `abort` becomes true);
//   merge()     writes the result back (map locked, local mapping paused): keyframes created
//               meanwhile follow their spanning-tree parent's correction, points created
//               meanwhile their reference keyframe's.
#pragma once

#include <atomic>
#include <memory>
#include <unordered_map>
#include <utility>
#include <vector>

#include "map/map.h"
#include "optimize/bundle_adjuster.h"

namespace darkslam::slam {

struct GlobalBaProblem {
  std::vector<map::KeyFramePtr> keyframes;
  std::vector<map::MapPointPtr> points;
  std::vector<optimize::BAKeyframe> ba_keyframes;
  std::vector<optimize::BAPoint> ba_points;
  std::vector<optimize::BAObservation> observations;
};

struct GlobalBaMergeStats {
  size_t keyframes_optimized = 0;
  size_t keyframes_propagated = 0;  // created during the optimization
  size_t points_optimized = 0;
  size_t points_propagated = 0;
};

// A copy of the map's problem (`lock` holds `map`). The map's first keyframe is fixed (gauge).
GlobalBaProblem global_ba_snapshot(const map::MapGuard& lock, const map::Map& map);
// True when it ran to the end (not aborted).
bool global_ba_solve(GlobalBaProblem& problem, const optimize::PinholeIntrinsics& intrinsics, int iterations,
                     const std::atomic<bool>* abort, optimize::BaSolver solver = optimize::BaSolver::Ceres);
// Keyframe -> its pose T_c_w before and after a correction.
using KeyframeCorrections = std::unordered_map<map::KeyFrame*, std::pair<SE3, SE3>>;
// Keyframes created while a solver ran on a snapshot (not in `moved`) follow their
// spanning-tree parent: a child keeps its pose relative to its parent. Adds them to `moved`
// (`lock` holds `map`) and returns how many.
size_t propagate_to_new_keyframes(const map::MapGuard& lock, const map::Map& map, KeyframeCorrections& moved);

// Writes the solution back (`lock` holds `map`; the caller has paused local mapping).
GlobalBaMergeStats global_ba_merge(const map::MapGuard& lock, map::Map& map, const GlobalBaProblem& problem);

}  // namespace darkslam::slam
