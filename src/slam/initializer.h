// Monocular initialization: keeps a reference frame, matches later frames to it
// (ORB-SLAM2's SearchForInitialization) and runs the two-view reconstruction. Says why it has
// not initialized yet, frame by frame.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "geometry/camera.h"
#include "geometry/two_view.h"
#include "slam/frame.h"
#include "slam/options.h"

namespace darkslam::slam {

struct InitializationResult {
  bool ok = false;
  std::string status;             // why not yet (or what was accepted)
  Frame reference;                // the first view
  std::vector<int> matches12;     // reference keypoint -> current keypoint (-1: none)
  geometry::TwoViewResult two_view;  // per match of matches12, in match order
  std::vector<std::pair<int, int>> pairs;  // (reference keypoint, current keypoint) per two-view input
};

class Initializer {
 public:
  Initializer(const SlamOptions& options, const geometry::PinholeCamera& camera);
  // Feeds one frame (features from the initialization extractor).
  InitializationResult process(const Frame& frame);
  void reset() { reference_.reset(); }
  bool has_reference() const { return reference_.has_value(); }

 private:
  const SlamOptions& options_;
  const geometry::PinholeCamera& camera_;
  std::optional<Frame> reference_;
  std::vector<Vec2> prev_matched_px_;  // where each reference keypoint was last matched
  uint64_t attempt_ = 0;
};

}  // namespace darkslam::slam
