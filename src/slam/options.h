// Every tunable of the SLAM core with its default, read from the settings file (ORB-SLAM2 keys
// plus our own "DarkSLAM.*" keys) and echoed at start-up. SlamOptions::option_table() lists
// every key with its field, range and doc; loading, validation, the start-up echo and README's
// table (`darkslam options --markdown`) are made from it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "feature/orb_extractor.h"
#include "geometry/two_view.h"
#include "io/option_table.h"
#include "io/settings.h"
#include "optimize/bundle_adjuster.h"

namespace darkslam::slam {

// The SLAM system's default ORBextractor.quadtreeOversample (the extractor's own default is 1,
// ORB-SLAM2's one corner per quadtree node).
constexpr double kDefaultQuadtreeOversample = 3.0;

// Search windows, ratio tests and counts of tracking (slam/tracking.cpp); ORB-SLAM2's values.
struct TrackingSearchOptions {
  double motion_radius_px = 15;          // constant-velocity window (level-0 px; doubled when too few)
  double motion_nn_ratio = 0.9;          // best / second-best descriptor distance there
  int motion_min_matches = 20;           // fewer: the motion model failed
  double wide_nn_ratio = 0.8;            // the wide window (wideRadius) ...
  double wide_distinct_sigmas = 3.0;     // ... keeps matches this many sigmas better than any look-alike
  double reference_nn_ratio = 0.7;       // reference-keyframe tracking by bag of words
  int reference_min_matches = 15;        // fewer: reference tracking failed
  double local_radius_px = 1.0;          // local-map search window, times the level's scale ...
  double local_radius_after_reloc_px = 3.0;  // ... and in the 2 frames after a relocalization
  double local_nn_ratio = 0.8;
  double local_min_view_cos = 0.5;       // a point is searched when seen within 60 deg of its mean view
  int local_max_keyframes = 80;          // local map: keyframes seeing the frame's points and their neighbours
  int local_covisibles = 10;             // best covisible neighbours taken per such keyframe
  int min_inliers_after_reloc = 50;      // local-map inliers needed in the second after a relocalization
  int small_map_keyframes = 5;           // a lost map this small is replaced at once, not relocalized in
  // Frames after a relocalized one that must each confirm it against the local map.
  int relocalize_confirm_frames = 2;
  // Tracking's match share (inliers over local-map points in view) is kept over this long, and
  // at least this many frames, as what a relocalization must match (relocalizeMinMatchShare).
  double match_share_seconds = 3.0;
  int match_share_min_frames = 10;
  // Frames further apart than this are not consecutive for the speeds the relocalization's
  // motion bound keeps (slam/motion_bound.h).
  double speed_sample_max_gap_s = 0.5;
  double speed_window_s = 5.0;           // ... the fastest speed of this long is the bound's
  double reach_depth_share = 0.25;       // ... plus this share of the reference's median depth
};

// Relocalization (slam/relocalizer.cpp; Mur-Artal et al. 2015, Sec. V-B).
struct RelocalizationOptions {
  double nn_ratio = 0.75;          // bag-of-words matches with a candidate keyframe
  int min_candidate_matches = 15;  // a candidate needs this many
  int max_candidates = 5;          // best raw database scores added to ORB-SLAM2's candidates
  int pnp_iterations = 300;        // EPnP RANSAC
  double pnp_error_px = 4.0;
  double pnp_confidence = 0.99;
  int pnp_min_inliers = 10;        // after RANSAC and after the first pose optimization
  int min_inliers = 50;            // accepted with this many after the guided searches
  int covisibles = 10;             // the candidate's best neighbours projected in the guided search
  double guided_radius_px = 10;    // first guided search: window ...
  int guided_max_distance = 100;   // ... and largest descriptor distance
  int fine_min_inliers = 30;       // a second, narrower search when at least this many
  double fine_radius_px = 3;
  int fine_max_distance = 64;
  double guided_nn_ratio = 0.9;    // ratio test of both guided searches (ORB-SLAM2's SearchByProjection)
};

// Loop detection and verification (slam/loop_detector.h).
struct LoopDetectorOptions {
  int min_keyframes = 10;          // no detection in a map with fewer keyframes ...
  int keyframes_after_loop = 10;   // ... or this soon after the last loop
  int consecutive_keyframes = 3;   // with consistent candidate groups, the current one included
  double bow_nn_ratio = 0.75;      // bag-of-words matches with a candidate
  int min_bow_matches = 20;
  int min_sim3_inliers = 20;
  double search_radius_px = 10;    // projecting the loop's covisible points
  int min_total_matches = 40;
  // Database candidates share at least this share of the best candidate's common words (ORB-SLAM2).
  double min_common_words_ratio = 0.8;
  double sim3_search_radius_px = 7.5;  // SearchBySim3's window, times the level's scale (ORB-SLAM2)
  double guided_nn_ratio = 1.0;    // ratio test of the Sim(3)-guided searches (1: none, as ORB-SLAM2)
  uint64_t seed = 0;               // (SlamOptions::seed)
};

// When map merging takes a place found in an earlier map (slam/loop_closing.h, ORB-SLAM3's
// checks): confirmations of the match in the current keyframe's best covisible keyframes, or
// the same earlier map found on consecutive keyframes.
struct MapMergingOptions {
  int covisibles_checked = 3;    // of the current keyframe's best covisible keyframes ...
  int confirmations = 2;         // ... this many must confirm the match ...
  int min_matches = 40;          // ... each finding this many of the earlier map's points
  int consecutive_keyframes = 2; // or the earlier map found on this many keyframes in a row
};

struct SlamOptions {
  feature::OrbExtractorOptions extractor;  // ORBextractor.*
  // Initialization uses twice the features, as ORB-SLAM2's monocular mode does.
  int init_features_factor = 2;
  geometry::TwoViewOptions two_view;
  int init_min_keypoints = 100;      // a frame with fewer cannot start initialization
  int init_search_window = 100;      // px, matching the reference frame to the current one
  double init_nn_ratio = 0.9;        // best / second-best descriptor distance of those matches
  // Initialization matches the finest pyramid level's keypoints (ORB-SLAM2's
  // SearchForInitialization) and, when those fall short of the matches a pair needs, the
  // keypoints of this many levels from the finest, each within its own level
  // (DarkSLAM.init.matchLevels; 0: every level; 1: the finest only, as ORB-SLAM2). In the dark
  // the finest level is the noisiest: at 0.3 lx it matched 55-88 keypoints between
  // consecutive frames, every level 600-700.
  int init_match_levels = 0;
  int init_max_frames = 30;          // a reference older than this is replaced (too much motion)
  int init_min_map_points = 100;     // after the initial BA, else start again
  int init_ba_iterations = 20;       // the initial map's bundle adjustment
  // A pair needs matches for this share of the reference's keypoints (between two-view's
  // minTriangulated and minMatches; Initializer::points_needed).
  double init_match_share = 0.05;
  double frame_rate_hz = 30.0;       // Camera.fps; keyframe spacing in frames

  int min_inliers_tracking = 30;     // local-map tracking succeeds with at least this many
  int min_inliers_motion = 10;       // motion-model / reference tracking before the local map
  double keyframe_ref_ratio = 0.9;   // new keyframe when tracking fewer than this of the ref's points
  int keyframe_min_inliers = 15;     // ... and more than this many
  TrackingSearchOptions search;
  RelocalizationOptions relocalization;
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
  // Keyframes sharing at least this many points are linked in the covisibility graph (ORB-SLAM's
  // theta_min; KeyFrame::update_connections).
  int min_covisibility_weight = 15;
  // A new point is on probation for this many keyframes after its first; from one keyframe
  // before the end of it, it is culled when at most probation_min_observations keyframes see it
  // (ORB-SLAM2's 3 and 2, monocular).
  int probation_keyframes = 3;
  int probation_min_observations = 2;
  // The two keypoints of a new point must be at pyramid levels whose scale ratio matches their
  // distance ratio within this times the scale factor (ORB-SLAM2's 1.5).
  double triangulation_scale_factor = 1.5;
  int covisible_for_triangulation = 20;
  // Culling (ORB-SLAM2's rules): a new point found in fewer than this share of the frames
  // that should have seen it goes; a keyframe goes when this share of its points is seen by
  // at least mapping_redundant_observers other keyframes at the same or a finer scale.
  double mapping_min_found_ratio = 0.25;
  double mapping_redundant_share = 0.9;
  int mapping_redundant_observers = 3;
  // A new keyframe's points are fused with its best covisible keyframes and each of those's
  // best ones (ORB-SLAM2's SearchInNeighbors: 20 and 5).
  int fuse_neighbours = 20;
  int fuse_second_neighbours = 5;
  double triangulation_min_baseline_ratio = 0.01;  // baseline / median depth of the neighbour
  // New points need rays at least this far apart (DarkSLAM.mapping.minParallaxDeg). ORB-SLAM2
  // uses 1.15 deg (cos 0.9998); a camera turning fast near a wall makes a keyframe every frame
  // with a few cm of baseline, and at that angle nothing in the new view gets triangulated.
  double triangulation_min_parallax_deg = 0.57;
  // A triangulation match must be this much closer (descriptor distance) than any look-alike
  // elsewhere on the epipolar line (DarkSLAM.mapping.epipolarRatio; 1: no test, as ORB-SLAM2;
  // feature/matcher.h EpipolarSearchOptions::nn_ratio).
  double triangulation_nn_ratio = 1.0;
  // The epipolar search for new points compares only keypoints under the same vocabulary node
  // (the keyframes' bag-of-words groups, ORB-SLAM2's SearchForTriangulation), not every pair
  // (DarkSLAM.mapping.epipolarByWords). Without a vocabulary every pair is compared.
  bool triangulation_by_words = true;
  // Motion-model tracking first corrects the constant-velocity prediction with unambiguous
  // matches in a window of this radius (level-0 px; DarkSLAM.tracking.wideRadius; 0: off).
  double motion_wide_radius_px = 0.0;
  bool local_mapping_thread = true;  // false: mapping runs inline (deterministic, for tests)
  // The local-mapping, loop-closing and global-BA threads add this to their nice value (Linux),
  // so that tracking and the pool threads of its enhancement and extraction get the cores first
  // (DarkSLAM.threads.backgroundNice; 0: the same priority as tracking).
  int background_thread_nice = 0;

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
  double loop_turn_allowance_deg = 20.0;  // the "+ 20 deg" of that rule
  LoopDetectorOptions loop_detector;
  MapMergingOptions merging;
  // Iterations of a global bundle adjustment of every map with tracked frames when the run ends,
  // before the final trajectories are written (DarkSLAM.finalBundleAdjustment; 0: none). Loop
  // closing's global BA runs when the loop closes; the keyframes and points added after it only
  // ever see local BAs. Not in localize-only runs (the loaded map stays as it is).
  int final_ba_iterations = 20;
  // The solver of every bundle adjustment (initial, local, loop closing's global, final):
  // DarkSLAM.ba.solver: schur (optimize/schur_bundle_adjuster.h: the same problem as Ceres,
  // 3-5x faster local BA with a third of the memory; Ceres beyond 300 free poses) or ceres.
  // Schur's CR medians were equal or higher on every fr1_rpy level and on kitti, slider and the
  // rendered rooms, with better worst runs (docs/benchmarks.md, "Bundle adjustment without Ceres").
  optimize::BaSolver ba_solver = optimize::BaSolver::Schur;
  // Final per-frame trajectory (DarkSLAM.refineFramePoses: 0|1): each tracked frame's pose,
  // recomposed from its reference keyframe, is refined once more at the end against the final
  // positions of the map points it matched (motion-only BA). Keeps up to
  // refine_max_observations matches per frame (16 bytes each) for the whole run.
  bool refine_frame_poses = true;
  int refine_max_observations = 200;  // DarkSLAM.refineFramePoses.maxObservations

  // What a run uses when no settings file sets a value: the struct's values with the SLAM
  // system's extractor defaults (quadtree oversample 3, noise-aware FAST thresholds).
  static SlamOptions defaults();
  // Every settings key, in README's order.
  static const io::OptionTable<SlamOptions>& option_table();
  // defaults() with every key the settings set. Throws darkslam::Error naming file, line and
  // key for a value of the wrong type or out of range.
  static SlamOptions from(const io::Settings& settings);
  // Keys of ours (DarkSLAM.*, ORBextractor.*) that the settings set and no row reads: typos,
  // as "FILE:LINE: KEY". (Other keys, Viewer.* and the like, belong to other programs.)
  static std::vector<std::string> unknown_keys(const io::Settings& settings);
  // The start-up echo: every key of option_table() with the value used, a line per group.
  std::string describe() const;
};

}  // namespace darkslam::slam
