// A camera pose kept relative to a keyframe follows every later correction of that keyframe
// (local and global bundle adjustment, loop closing): T_c_w = T_c_r * T_r_w. When r has been
// culled since, the chain climbs the spanning tree through each culled keyframe's pose relative
// to its parent at removal, which its map keeps (map::RetiredKeyframe; ORB-SLAM2's relative
// frame poses and mTcp).
#pragma once

#include "common/types.h"
#include "map/map.h"

namespace darkslam::slam {

// `map` holds (or held, for a culled keyframe) `reference`; `lock` holds `map`.
inline SE3 pose_from_reference(const map::MapGuard& lock, const map::Map& map, const map::KeyFrame& reference,
                               const SE3& T_c_r) {
  if (!reference.bad()) return T_c_r * reference.T_c_w();  // in the map, or still on its way there
  if (const auto T = map.pose_from(lock, reference.id(), T_c_r)) return *T;
  return T_c_r * reference.T_c_w();  // culled in another map: its last pose
}

}  // namespace darkslam::slam
