// Relocalization after tracking is lost (Mur-Artal et al. 2015, Sec. V-B): candidate keyframes,
// descriptor matches with their map points, PnP RANSAC, pose optimization and a guided search
// for more matches; accepted with DarkSLAM.relocalization.minInliers (50). The pose continues the same map.
//
// Candidates come from the map's bag-of-words keyframe database, and matches from the shared
// vocabulary nodes (frame.bow must be set). Without a vocabulary, every keyframe is a candidate
// and matched by brute force (slower, same acceptance).
#pragma once

#include <functional>
#include <string>

#include "geometry/camera.h"
#include "map/map.h"
#include "slam/frame.h"
#include "slam/options.h"

namespace darkslam::slam {

struct RelocalizationResult {
  bool ok = false;
  map::KeyFramePtr keyframe;  // the candidate that worked
  int inliers = 0;
  std::string note;
};

// Says why a relocalized pose cannot be right (empty: it can): MotionBound::check. Called
// with the map locked.
using PoseCheck = std::function<std::string(const map::MapGuard& lock, const SE3& T_c_w)>;

// On success frame.T_c_w and frame.points are set. A candidate whose pose `check` rejects is
// passed over for the next one. Locks the map itself: to find the candidates and copy their
// matches, and to refine and check their poses; the PnP RANSACs run on the copies without it.
RelocalizationResult relocalize(Frame& frame, map::Map& map, const geometry::PinholeCamera& camera,
                                const SlamOptions& options, const PoseCheck& check = {});

}  // namespace darkslam::slam
