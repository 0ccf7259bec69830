// A camera pose kept relative to a keyframe follows every later correction of that keyframe
// (local and global bundle adjustment, loop closing): T_c_w = T_c_r * T_r_w. When r has been
// culled since, the chain climbs the spanning tree through each removed keyframe's pose relative
// to its parent at removal (ORB-SLAM2's relative frame poses and mTcp).
#pragma once

#include "common/types.h"
#include "map/keyframe.h"

namespace darkslam::slam {

// The caller holds the map mutex (or no other thread runs).
inline SE3 pose_from_reference(const map::KeyFrame& reference, const SE3& T_c_r) {
  const map::KeyFrame* k = &reference;
  SE3 T_c_k = T_c_r;
  // Parents have smaller ids than their children, so the climb ends.
  while (k->bad() && k->parent()) {
    T_c_k = T_c_k * k->T_c_parent();
    k = k->parent();
  }
  return T_c_k * k->T_c_w();
}

}  // namespace darkslam::slam
