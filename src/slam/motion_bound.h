// Where a lost camera can be. A camera moves continuously, so a short time after the last
// tracked frame it is near where that frame was: within the distance it could travel in the
// time lost at the speeds it was seen moving, plus a share of the distance to what it looked
// at (the last pose itself is uncertain by about that much when tracking fails). Repeated
// patterns defeat place recognition: the rendered room has calibration charts of the same
// layout on opposite walls, and a lost forward camera relocalized 2.6-3.3 m away and 87-172
// degrees off, 0.4 s after the loss, with 57-113 PnP inliers, and tracked on in the wrong place
// (docs/benchmarks.md, "Relocalization that respects how far the camera can have moved"). A
// relocalization is checked against this bound; the bound widens with the time lost, so that a
// camera carried elsewhere relocalizes once the time makes the new place reachable.
//
// Distances are in map units and angles in radians: speeds are measured in the same map, so
// the bound needs no metric scale.
#pragma once

#include <cstdint>
#include <deque>
#include <string>

#include "common/types.h"
#include "map/keyframe.h"
#include "map/map.h"

namespace darkslam::slam {

struct MotionBoundOptions {
  // The camera moves at most this many times as fast as the fastest it was seen moving in the
  // last window_s (DarkSLAM.tracking.relocalizeSpeedFactor; 0: no bound).
  double speed_factor = 3.0;
  double window_s = 5.0;
  // Added to the reachable distance: this share of the reference keyframe's median depth.
  double depth_share = 0.25;
  // Added to the reachable angle: half the horizontal field of view (a view that still overlaps
  // the last one is always reachable); set from the camera.
  double min_angle_rad = 0.5;
  // Frames further apart than this are not consecutive: their motion says little about speed.
  double max_sample_gap_s = 0.5;
};

class MotionBound {
 public:
  explicit MotionBound(MotionBoundOptions options = {}) : options_(options) {}

  // Every tracked frame of map `map_id`, with its reference keyframe (the pose is kept relative
  // to it, so that it follows later corrections of the map). The caller holds the map mutex.
  void observe(int map_id, const map::KeyFramePtr& reference, const SE3& T_c_w, int64_t t_ns);
  // Forgets the speeds (a new map: they are in another map's units).
  void reset();

  // Empty when a camera at T_c_w in `map` at t_ns is reachable from the last tracked frame of
  // that map (or when there is none), else why not. `lock` holds `map`.
  std::string check(const map::MapGuard& lock, const map::Map& map, const SE3& T_c_w, int64_t t_ns) const;

  double max_speed() const;        // map units per second, over the window
  double max_turn_rate() const;    // radians per second, over the window

 private:
  struct Sample {
    int64_t t_ns;
    double speed;
    double turn_rate;
  };
  MotionBoundOptions options_;
  std::deque<Sample> samples_;
  bool has_last_ = false;
  int map_id_ = 0;
  map::KeyFramePtr reference_;
  SE3 T_c_r_;
  SE3 last_T_c_w_;
  int64_t last_t_ns_ = 0;
};

}  // namespace darkslam::slam
