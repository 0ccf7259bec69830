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
  // Matches a pair needs, and map points the initial map must keep after its bundle adjustment.
  int min_points = 0;
  // Not initialized because the camera only rotated since the reference (TwoViewResult::
  // rotation_only): the rotation is known, R_c_ref, the position is not (no baseline yet).
  bool rotation_only = false;
  Mat33 R_c_ref = Mat33::Identity();
  size_t reference_index = 0;  // with rotation_only: the reference frame's index
};

class Initializer {
 public:
  Initializer(const SlamOptions& options, const geometry::PinholeCamera& camera);
  // Feeds one frame (features from the initialization extractor).
  InitializationResult process(const Frame& frame);
  void reset() {
    reference_.reset();
    ambiguity_.reset();
  }
  // ORB-SLAM2 asks for 100 matches of its 2000 initialization keypoints (5%). A small image
  // offers fewer keypoints (slider_depth, 240x180: about 480), and 100 of them is most of what
  // survives the motion: the reference was replaced every other frame and parallax never grew.
  // The same share is asked of every frame, between two-view's min_triangulated good points and
  // DarkSLAM.init.minMatches (SlamOptions::init_match_share, DarkSLAM.init.matchShare: 0.05).
  // The coarsest pyramid level whose keypoints are matched (SlamOptions::init_match_levels).
  int max_match_level() const;
  int points_needed(int reference_keypoints) const;
  bool has_reference() const { return reference_.has_value(); }

 private:
  const SlamOptions& options_;
  const geometry::PinholeCamera& camera_;
  // A pair whose two-view reconstruction was ambiguous (the homography's two-fold decomposition),
  // kept until a later frame chooses between its candidates (geometry::resolve_with_third_view).
  struct Ambiguity {
    size_t frame_index = 0;
    std::vector<std::pair<int, int>> pairs;  // (reference keypoint, that frame's keypoint)
    std::vector<geometry::MotionCandidate> candidates;
    bool planar = false;
  };
  void set_reference(const Frame& frame);
  // A later frame (its matches with the reference) against the kept ambiguity: the result when
  // it chooses, else nullopt with why in `why`.
  std::optional<InitializationResult> resolve_ambiguity(const Frame& frame, const std::vector<int>& matches12,
                                                        int min_points, std::string& why) const;

  std::optional<Frame> reference_;
  std::vector<Vec2> prev_matched_px_;  // where each reference keypoint was last matched
  std::optional<Ambiguity> ambiguity_;
  uint64_t attempt_ = 0;
};

}  // namespace darkslam::slam
