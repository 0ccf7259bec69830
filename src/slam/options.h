// Every tunable of the SLAM core with its default, read from the settings file (ORB-SLAM2 keys
// plus our own "DarkSLAM.*" keys) and echoed at start-up.
#pragma once

#include <cstdint>
#include <string>

#include "feature/orb_extractor.h"
#include "geometry/two_view.h"
#include "io/settings.h"
#include "optimize/bundle_adjuster.h"

namespace darkslam::slam {

// The SLAM system's default ORBextractor.quadtreeOversample (the extractor's own default is 1,
// ORB-SLAM2's one corner per quadtree node).
constexpr double kDefaultQuadtreeOversample = 3.0;

struct SlamOptions {
  feature::OrbExtractorOptions extractor;  // ORBextractor.*
  // Initialization uses twice the features, as ORB-SLAM2's monocular mode does.
  int init_features_factor = 2;
  geometry::TwoViewOptions two_view;
  int init_min_keypoints = 100;      // a frame with fewer cannot start initialization
  int init_search_window = 100;      // px, matching the reference frame to the current one
  // Initialization matches the finest pyramid level's keypoints (ORB-SLAM2's
  // SearchForInitialization) and, when those fall short of the matches a pair needs, the
  // keypoints of this many levels from the finest, each within its own level
  // (DarkSLAM.init.matchLevels; 0: every level; 1: the finest only, as ORB-SLAM2). In the dark
  // the finest level is the noisiest: at 0.3 lx it matched 55-88 keypoints between
  // consecutive frames, every level 600-700.
  int init_match_levels = 0;
  int init_max_frames = 30;          // a reference older than this is replaced (too much motion)
  int init_min_map_points = 100;     // after the initial BA, else start again
  double frame_rate_hz = 30.0;       // Camera.fps; keyframe spacing in frames

  int min_inliers_tracking = 30;     // local-map tracking succeeds with at least this many
  int min_inliers_motion = 10;       // motion-model / reference tracking before the local map
  double keyframe_ref_ratio = 0.9;   // new keyframe when tracking fewer than this of the ref's points
  // A lost tracker relocalizes for this long (frames with keypoints to relocalize with, at
  // frame_rate_hz), then starts a new map; an earlier map is merged back in when place
  // recognition finds it again (slam/map_merging.h). ORB-SLAM3's atlas starts one at once.
  double lost_seconds_before_new_map = 0.25;
  // false: a lost tracker does not relocalize but starts a new map at once, and earlier maps
  // come back only by merging (DarkSLAM.tracking.relocalize: 0; to study merging alone).
  bool relocalize = true;
  // A relocalized pose must be reachable from the last tracked one: at most this many times the
  // fastest speed and turn rate of the last 5 s, times the time lost, plus a quarter of the
  // scene depth and half the field of view (slam/motion_bound.h;
  // DarkSLAM.tracking.relocalizeSpeedFactor; 0: any pose).
  double relocalize_speed_factor = 3.0;
  // A relocalized frame must match at least this share of what tracking matched (inliers over
  // local-map points in view, median of the last 3 s; DarkSLAM.tracking.relocalizeMinMatchShare;
  // 0: no check).
  double relocalize_min_match_share = 0.5;

  int local_ba_iterations = 5;       // first pass (then 10 without outliers)
  int covisible_for_triangulation = 20;
  // New points need rays at least this far apart (DarkSLAM.mapping.minParallaxDeg). ORB-SLAM2
  // uses 1.15 deg (cos 0.9998); a camera turning fast near a wall makes a keyframe every frame
  // with a few cm of baseline, and at that angle nothing in the new view gets triangulated.
  double triangulation_min_parallax_deg = 0.57;
  // A triangulation match must be this much closer (descriptor distance) than any look-alike
  // elsewhere on the epipolar line (DarkSLAM.mapping.epipolarRatio; 1: no test, as ORB-SLAM2;
  // feature/matcher.h EpipolarSearchOptions::nn_ratio).
  double triangulation_nn_ratio = 1.0;
  // Motion-model tracking first corrects the constant-velocity prediction with unambiguous
  // matches in a window of this radius (level-0 px; DarkSLAM.tracking.wideRadius; 0: off).
  double motion_wide_radius_px = 0.0;
  bool local_mapping_thread = true;  // false: mapping runs inline (deterministic, for tests)

  uint64_t seed = 0;                 // RANSAC sampling
  // Bag-of-words vocabulary (DarkSLAM.vocabulary): empty = default_vocabulary_path(),
  // "none" = no vocabulary (brute-force relocalization, no loop closing).
  std::string vocabulary;
  // Loop closing (DarkSLAM.loopClosing: 0|1); it runs only with a vocabulary.
  bool loop_closing = true;
  // Iterations of the global bundle adjustment after a loop (DarkSLAM.loopClosing.globalBAIterations; 0: none).
  int global_ba_iterations = 10;
  // A loop is refused when the rotation it corrects is more than this share of the rotation
  // turned since the loop keyframe (+ 20 deg): drift cannot undo most of a turn the tracker
  // followed (DarkSLAM.loopClosing.maxRotationShare; 0: no check, as ORB-SLAM2).
  double loop_max_rotation_share = 0.5;
  static constexpr double kLoopTurnAllowanceDeg = 20.0;  // the "+ 20 deg" of that rule
  // Iterations of a global bundle adjustment of every map with tracked frames when the run ends,
  // before the final trajectories are written (DarkSLAM.finalBundleAdjustment; 0: none). Loop
  // closing's global BA runs when the loop closes; the keyframes and points added after it only
  // ever see local BAs. Not in localize-only runs (the loaded map stays as it is).
  int final_ba_iterations = 20;
  // The solver of every bundle adjustment (initial, local, loop closing's global, final):
  // DarkSLAM.ba.solver: ceres (the reference) or schur (optimize/schur_bundle_adjuster.h: the
  // same problem with a fraction of the memory).
  optimize::BaSolver ba_solver = optimize::BaSolver::Ceres;
  // Final per-frame trajectory (DarkSLAM.refineFramePoses: 0|1): each tracked frame's pose,
  // recomposed from its reference keyframe, is refined once more at the end against the final
  // positions of the map points it matched (motion-only BA). Keeps up to
  // refine_max_observations matches per frame (16 bytes each) for the whole run.
  bool refine_frame_poses = true;
  int refine_max_observations = 200;  // DarkSLAM.refineFramePoses.maxObservations

  // Throws darkslam::Error (file:line via Settings) for invalid values.
  static SlamOptions from(const io::Settings& settings);
  std::string describe() const;
};

}  // namespace darkslam::slam
