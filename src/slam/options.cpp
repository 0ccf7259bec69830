#include "slam/options.h"

#include <fmt/format.h>

#include <algorithm>
#include <limits>

#include "common/error.h"

namespace darkslam::slam {

namespace {

using O = SlamOptions;
constexpr int kMany = std::numeric_limits<int>::max();

void add_init(io::OptionTable<O>& t) {
  t.push_back(io::integer_option<O>("DarkSLAM.init.featuresFactor", DARKSLAM_FIELD(init_features_factor), 1, 16,
                                    "initialization extracts this many times nFeatures (ORB-SLAM2: 2)"));
  t.push_back(io::integer_option<O>("DarkSLAM.init.minKeypoints", DARKSLAM_FIELD(init_min_keypoints), 0, kMany,
                                    "a frame with fewer keypoints cannot start or finish initialization"));
  t.push_back(io::integer_option<O>("DarkSLAM.init.searchWindow", DARKSLAM_FIELD(init_search_window), 1, kMany,
                                    "px; window of the reference-to-current matches"));
  t.push_back(io::number_option<O>("DarkSLAM.init.ratio", DARKSLAM_FIELD(init_nn_ratio), io::Interval{0, 1, true},
                                   "best / second-best descriptor distance of those matches"));
  t.push_back(io::integer_option<O>("DarkSLAM.init.matchLevels", DARKSLAM_FIELD(init_match_levels), 0, 32,
                                    "levels matched when the finest falls short (0: every level; 1: the finest only, as ORB-SLAM2)"));
  t.push_back(io::integer_option<O>("DarkSLAM.init.maxFrames", DARKSLAM_FIELD(init_max_frames), 1, kMany,
                                    "a reference older than this many frames is replaced"));
  t.push_back(io::integer_option<O>("DarkSLAM.init.minMapPoints", DARKSLAM_FIELD(init_min_map_points), 1, kMany,
                                    "points the initial map keeps after its BA (at most; fewer when the pair needed fewer matches)"));
  t.push_back(io::integer_option<O>("DarkSLAM.init.baIterations", DARKSLAM_FIELD(init_ba_iterations), 1, kMany,
                                    "iterations of the initial map's bundle adjustment"));
  t.push_back(io::number_option<O>("DarkSLAM.init.minParallaxDeg", DARKSLAM_FIELD(two_view.min_parallax_deg),
                                   io::Interval{0, 90, false, true}, "deg; parallax that minTriangulated points need"));
  t.push_back(io::integer_option<O>("DarkSLAM.init.minTriangulated", DARKSLAM_FIELD(two_view.min_triangulated), 1,
                                    kMany, "good points a motion hypothesis needs"));
  t.push_back(io::integer_option<O>("DarkSLAM.init.minMatches", DARKSLAM_FIELD(two_view.min_matches), 8, kMany,
                                    "most matches a pair needs (5% of the reference's keypoints, at least 50, at most this)"));
  t.push_back(io::integer_option<O>("DarkSLAM.init.ransacIterations", DARKSLAM_FIELD(two_view.ransac_iterations), 1,
                                    kMany, "RANSAC iterations of H and F"));
  t.push_back(io::number_option<O>("DarkSLAM.init.sigmaPx", DARKSLAM_FIELD(two_view.sigma_px), io::above(0),
                                   "px; measurement noise of H and F scoring (level 0)"));
  t.push_back(io::number_option<O>("DarkSLAM.init.minGoodFraction", DARKSLAM_FIELD(two_view.min_good_fraction),
                                   io::within(0, 1), "share of the model's inliers the chosen motion must triangulate"));
  t.push_back(io::number_option<O>("DarkSLAM.init.homographyRatio", DARKSLAM_FIELD(two_view.homography_ratio),
                                   io::within(0, 1), "H is chosen when its share of the H + F score exceeds this"));
  t.push_back(io::number_option<O>("DarkSLAM.init.ambiguityRatio", DARKSLAM_FIELD(two_view.ambiguity_ratio),
                                   io::within(0, 1), "F: the second-best motion must have fewer good points than this share of the best"));
  t.push_back(io::number_option<O>("DarkSLAM.init.homographyAmbiguityRatio",
                                   DARKSLAM_FIELD(two_view.homography_ambiguity_ratio), io::within(0, 1),
                                   "the same for H's decompositions"));
  t.push_back(io::number_option<O>("DarkSLAM.init.matchShare", DARKSLAM_FIELD(init_match_share), io::within(0, 1),
                                   "a pair needs matches for this share of the reference's keypoints (see minMatches)"));
  t.push_back(io::number_option<O>("DarkSLAM.init.checkErrorSigmas", DARKSLAM_FIELD(two_view.check_error_sigmas),
                                   io::above(0), "a triangulated point reprojects within this many sigmas in both views"));
  t.push_back(io::number_option<O>("DarkSLAM.init.infiniteParallaxCos", DARKSLAM_FIELD(two_view.infinite_parallax_cos),
                                   io::within(0, 1), "rays whose angle has a cosine above this: a point at infinity, no parallax"));
}

void add_tracking(io::OptionTable<O>& t) {
  const io::Interval ratio{0, 1, true};
  t.push_back(io::integer_option<O>("DarkSLAM.tracking.minInliers", DARKSLAM_FIELD(min_inliers_tracking), 1, kMany,
                                    "local-map tracking succeeds with this many inliers"));
  t.push_back(io::integer_option<O>("DarkSLAM.tracking.minInliersMotion", DARKSLAM_FIELD(min_inliers_motion), 1, kMany,
                                    "motion-model or reference-keyframe tracking, before the local map"));
  t.push_back(io::integer_option<O>("DarkSLAM.tracking.minInliersAfterReloc", DARKSLAM_FIELD(search.min_inliers_after_reloc),
                                    1, kMany, "local-map inliers needed in the second after a relocalization"));
  t.push_back(io::number_option<O>("DarkSLAM.tracking.motionRadius", DARKSLAM_FIELD(search.motion_radius_px), io::above(0),
                                   "px; constant-velocity search window (doubled when too few matches)"));
  t.push_back(io::number_option<O>("DarkSLAM.tracking.motionRatio", DARKSLAM_FIELD(search.motion_nn_ratio), ratio,
                                   "best / second-best descriptor distance there (1: no test)"));
  t.push_back(io::integer_option<O>("DarkSLAM.tracking.motionMinMatches", DARKSLAM_FIELD(search.motion_min_matches), 1,
                                    kMany, "the motion model fails with fewer matches"));
  t.push_back(io::number_option<O>("DarkSLAM.tracking.wideRadius", DARKSLAM_FIELD(motion_wide_radius_px),
                                   io::within(0, 500),
                                   "px; 0: off; first corrects the prediction with unambiguous matches in this window (repeated texture)"));
  t.push_back(io::number_option<O>("DarkSLAM.tracking.wideRatio", DARKSLAM_FIELD(search.wide_nn_ratio), ratio,
                                   "ratio test in that wide window"));
  t.push_back(io::number_option<O>("DarkSLAM.tracking.wideDistinctSigmas", DARKSLAM_FIELD(search.wide_distinct_sigmas),
                                   io::at_least(0), "a wide match must beat any look-alike by this many distance sigmas"));
  t.push_back(io::number_option<O>("DarkSLAM.tracking.referenceRatio", DARKSLAM_FIELD(search.reference_nn_ratio), ratio,
                                   "ratio test of reference-keyframe tracking (bag of words)"));
  t.push_back(io::integer_option<O>("DarkSLAM.tracking.referenceMinMatches", DARKSLAM_FIELD(search.reference_min_matches),
                                    1, kMany, "reference-keyframe tracking fails with fewer matches"));
  t.push_back(io::number_option<O>("DarkSLAM.tracking.localRadius", DARKSLAM_FIELD(search.local_radius_px),
                                   io::above(0), "local-map search window, times the level's scale"));
  t.push_back(io::number_option<O>("DarkSLAM.tracking.localRadiusAfterReloc",
                                   DARKSLAM_FIELD(search.local_radius_after_reloc_px), io::above(0),
                                   "the same in the 2 frames after a relocalization"));
  t.push_back(io::number_option<O>("DarkSLAM.tracking.localRatio", DARKSLAM_FIELD(search.local_nn_ratio), ratio,
                                   "ratio test of the local-map search"));
  t.push_back(io::number_option<O>("DarkSLAM.tracking.localMinViewCos", DARKSLAM_FIELD(search.local_min_view_cos),
                                   io::within(-1, 1), "a point is searched when seen within acos(this) of its mean view"));
  t.push_back(io::integer_option<O>("DarkSLAM.tracking.localKeyframes", DARKSLAM_FIELD(search.local_max_keyframes), 1,
                                    kMany, "most keyframes of the local map"));
  t.push_back(io::integer_option<O>("DarkSLAM.tracking.localCovisibles", DARKSLAM_FIELD(search.local_covisibles), 0,
                                    kMany, "best covisible neighbours added per keyframe that sees the frame"));
  t.push_back(io::integer_option<O>("DarkSLAM.tracking.smallMapKeyframes", DARKSLAM_FIELD(search.small_map_keyframes), 0,
                                    kMany, "a lost map with at most this many keyframes is replaced at once"));
  t.push_back(io::number_option<O>("DarkSLAM.tracking.lostSecondsBeforeNewMap", DARKSLAM_FIELD(lost_seconds_before_new_map),
                                   io::at_least(0), "s of usable frames a lost tracker relocalizes before it starts a new map"));
  t.push_back(io::flag_option<O>("DarkSLAM.tracking.relocalize", DARKSLAM_FIELD(relocalize),
                                 "0: a lost tracker starts a new map at once (earlier maps come back by merging)"));
  t.push_back(io::number_option<O>("DarkSLAM.tracking.relocalizeSpeedFactor", DARKSLAM_FIELD(relocalize_speed_factor),
                                   io::at_least(0), "a relocalized pose within this many times the fastest motion of the last speedWindow (0: any)"));
  t.push_back(io::number_option<O>("DarkSLAM.tracking.relocalizeMinMatchShare",
                                   DARKSLAM_FIELD(relocalize_min_match_share), io::within(0, 1),
                                   "a relocalized frame matches at least this share of what tracking matched (0: no check)"));
  t.push_back(io::integer_option<O>("DarkSLAM.tracking.relocalizeConfirmFrames",
                                    DARKSLAM_FIELD(search.relocalize_confirm_frames), 0, kMany,
                                    "frames after a relocalized one that must each confirm it against the local map"));
  t.push_back(io::number_option<O>("DarkSLAM.tracking.matchShareSeconds", DARKSLAM_FIELD(search.match_share_seconds),
                                   io::above(0), "s of tracking's match shares that relocalizeMinMatchShare compares with ..."));
  t.push_back(io::integer_option<O>("DarkSLAM.tracking.matchShareMinFrames", DARKSLAM_FIELD(search.match_share_min_frames),
                                    1, kMany, "... and at least this many frames of them (fewer: no check)"));
  t.push_back(io::number_option<O>("DarkSLAM.tracking.speedSampleMaxGap", DARKSLAM_FIELD(search.speed_sample_max_gap_s),
                                   io::above(0), "s; frames further apart give no speed for relocalizeSpeedFactor ..."));
  t.push_back(io::number_option<O>("DarkSLAM.tracking.speedWindow", DARKSLAM_FIELD(search.speed_window_s), io::above(0),
                                   "s; ... whose bound is the fastest speed and turn of this long ..."));
  t.push_back(io::number_option<O>("DarkSLAM.tracking.reachDepthShare", DARKSLAM_FIELD(search.reach_depth_share),
                                   io::at_least(0), "... plus this share of the reference keyframe's median depth"));
  t.push_back(io::number_option<O>("DarkSLAM.keyframe.refRatio", DARKSLAM_FIELD(keyframe_ref_ratio), ratio,
                                   "a new keyframe when tracking fewer than this share of the reference's points"));
  t.push_back(io::integer_option<O>("DarkSLAM.keyframe.minInliers", DARKSLAM_FIELD(keyframe_min_inliers), 0, kMany,
                                    "... and more than this many inliers"));
}

void add_relocalization(io::OptionTable<O>& t) {
  const std::string k = "DarkSLAM.relocalization.";
  t.push_back(io::number_option<O>(k + "ratio", DARKSLAM_FIELD(relocalization.nn_ratio), io::Interval{0, 1, true},
                                   "ratio test of the bag-of-words matches with a candidate"));
  t.push_back(io::integer_option<O>(k + "minCandidateMatches", DARKSLAM_FIELD(relocalization.min_candidate_matches), 4,
                                    kMany, "a candidate keyframe needs this many matches"));
  t.push_back(io::integer_option<O>(k + "maxCandidates", DARKSLAM_FIELD(relocalization.max_candidates), 1, kMany,
                                    "best raw database scores added to ORB-SLAM2's candidates"));
  t.push_back(io::integer_option<O>(k + "pnpIterations", DARKSLAM_FIELD(relocalization.pnp_iterations), 1, kMany,
                                    "EPnP RANSAC iterations"));
  t.push_back(io::number_option<O>(k + "pnpErrorPx", DARKSLAM_FIELD(relocalization.pnp_error_px), io::above(0),
                                   "px; EPnP RANSAC inlier threshold"));
  t.push_back(io::number_option<O>(k + "pnpConfidence", DARKSLAM_FIELD(relocalization.pnp_confidence),
                                   io::Interval{0, 1, true, true}, "EPnP RANSAC confidence"));
  t.push_back(io::integer_option<O>(k + "pnpMinInliers", DARKSLAM_FIELD(relocalization.pnp_min_inliers), 4, kMany,
                                    "inliers after RANSAC and after the first pose optimization"));
  t.push_back(io::integer_option<O>(k + "minInliers", DARKSLAM_FIELD(relocalization.min_inliers), 4, kMany,
                                    "a relocalization is accepted with this many inliers"));
  t.push_back(io::integer_option<O>(k + "covisibles", DARKSLAM_FIELD(relocalization.covisibles), 0, kMany,
                                    "the candidate's best neighbours whose points the guided search projects too"));
  t.push_back(io::number_option<O>(k + "guidedRadius", DARKSLAM_FIELD(relocalization.guided_radius_px), io::above(0),
                                   "guided search window, times the level's scale"));
  t.push_back(io::integer_option<O>(k + "guidedMaxDistance", DARKSLAM_FIELD(relocalization.guided_max_distance), 0, 256,
                                    "largest descriptor distance (bits) of the guided search"));
  t.push_back(io::integer_option<O>(k + "fineMinInliers", DARKSLAM_FIELD(relocalization.fine_min_inliers), 0, kMany,
                                    "a second, narrower search when at least this many inliers"));
  t.push_back(io::number_option<O>(k + "fineRadius", DARKSLAM_FIELD(relocalization.fine_radius_px), io::above(0),
                                   "its window"));
  t.push_back(io::integer_option<O>(k + "fineMaxDistance", DARKSLAM_FIELD(relocalization.fine_max_distance), 0, 256,
                                    "its largest descriptor distance (bits)"));
  t.push_back(io::number_option<O>(k + "guidedRatio", DARKSLAM_FIELD(relocalization.guided_nn_ratio),
                                   io::Interval{0, 1, true}, "ratio test of both guided searches"));
}

void add_mapping(io::OptionTable<O>& t) {
  t.push_back(io::integer_option<O>("DarkSLAM.mapping.baIterations", DARKSLAM_FIELD(local_ba_iterations), 1, kMany,
                                    "local BA iterations of the first pass (then twice as many without outliers)"));
  t.push_back(io::integer_option<O>("DarkSLAM.mapping.minCovisibilityWeight", DARKSLAM_FIELD(min_covisibility_weight), 1,
                                    kMany, "keyframes sharing this many points are linked (else the best one)"));
  t.push_back(io::integer_option<O>("DarkSLAM.mapping.probationKeyframes", DARKSLAM_FIELD(probation_keyframes), 1, kMany,
                                    "keyframes a new point stays on probation ..."));
  t.push_back(io::integer_option<O>("DarkSLAM.mapping.probationMinObservations",
                                    DARKSLAM_FIELD(probation_min_observations), 0, kMany,
                                    "... culled from one keyframe before its end when seen by at most this many"));
  t.push_back(io::number_option<O>("DarkSLAM.mapping.scaleConsistencyFactor", DARKSLAM_FIELD(triangulation_scale_factor),
                                   io::above(0), "a new point's two levels agree with its distances within this times the scale factor"));
  t.push_back(io::integer_option<O>("DarkSLAM.mapping.covisibles", DARKSLAM_FIELD(covisible_for_triangulation), 1, kMany,
                                    "neighbours a new keyframe triangulates with"));
  t.push_back(io::number_option<O>("DarkSLAM.mapping.minParallaxDeg", DARKSLAM_FIELD(triangulation_min_parallax_deg),
                                   io::Interval{0, 90, false, true}, "deg; least angle between the rays of a new point (ORB-SLAM2: 1.15)"));
  t.push_back(io::number_option<O>("DarkSLAM.mapping.minBaselineRatio", DARKSLAM_FIELD(triangulation_min_baseline_ratio),
                                   io::at_least(0), "a neighbour triangulates when baseline / its median depth is at least this"));
  t.push_back(io::number_option<O>("DarkSLAM.mapping.epipolarRatio", DARKSLAM_FIELD(triangulation_nn_ratio),
                                   io::Interval{0, 1, true}, "a triangulation match this much closer than any look-alike on its epipolar line (1: no test)"));
  t.push_back(io::flag_option<O>("DarkSLAM.mapping.epipolarByWords", DARKSLAM_FIELD(triangulation_by_words),
                                 "triangulation compares only keypoints under the same vocabulary node, as ORB-SLAM2 (0: every pair)"));
  t.push_back(io::number_option<O>("DarkSLAM.mapping.minFoundRatio", DARKSLAM_FIELD(mapping_min_found_ratio),
                                   io::within(0, 1), "a new point found in fewer than this share of the frames that should see it is culled"));
  t.push_back(io::number_option<O>("DarkSLAM.mapping.redundantShare", DARKSLAM_FIELD(mapping_redundant_share),
                                   io::within(0, 1), "a keyframe with this share of its points seen elsewhere is culled ..."));
  t.push_back(io::integer_option<O>("DarkSLAM.mapping.redundantObservers", DARKSLAM_FIELD(mapping_redundant_observers), 1,
                                    kMany, "... by at least this many other keyframes at the same or a finer scale"));
  t.push_back(io::integer_option<O>("DarkSLAM.mapping.fuseNeighbours", DARKSLAM_FIELD(fuse_neighbours), 0, kMany,
                                    "a new keyframe's points are fused with this many of its best neighbours ..."));
  t.push_back(io::integer_option<O>("DarkSLAM.mapping.fuseSecondNeighbours", DARKSLAM_FIELD(fuse_second_neighbours), 0,
                                    kMany, "... and this many best neighbours of each"));
}

void add_loops_and_ba(io::OptionTable<O>& t) {
  const std::string k = "DarkSLAM.loopClosing.";
  t.push_back(io::text_option<O>("DarkSLAM.vocabulary", DARKSLAM_FIELD(vocabulary), "a .dsv file or none",
                                 "bag-of-words vocabulary (unset: $DARKSLAM_VOCAB or data/vocab; none: brute-force relocalization, no loops)"));
  t.push_back(io::flag_option<O>("DarkSLAM.loopClosing", DARKSLAM_FIELD(loop_closing), "loop closing (with a vocabulary)"));
  t.push_back(io::integer_option<O>(k + "globalBAIterations", DARKSLAM_FIELD(global_ba_iterations), 0, kMany,
                                    "global BA after a loop (0: none)"));
  t.push_back(io::number_option<O>(k + "maxRotationShare", DARKSLAM_FIELD(loop_max_rotation_share), io::at_least(0),
                                   "a loop may correct at most this share of the turn since its keyframe ... (0: any)"));
  t.push_back(io::number_option<O>(k + "turnAllowanceDeg", DARKSLAM_FIELD(loop_turn_allowance_deg), io::at_least(0),
                                   "deg; ... plus this"));
  t.push_back(io::integer_option<O>(k + "minKeyframes", DARKSLAM_FIELD(loop_detector.min_keyframes), 1, kMany,
                                    "no detection in a map with fewer keyframes ..."));
  t.push_back(io::integer_option<O>(k + "keyframesAfterLoop", DARKSLAM_FIELD(loop_detector.keyframes_after_loop), 0,
                                    kMany, "... or this few keyframes after the last loop"));
  t.push_back(io::integer_option<O>(k + "consecutiveKeyframes", DARKSLAM_FIELD(loop_detector.consecutive_keyframes), 1,
                                    kMany, "keyframes in a row with consistent candidates"));
  t.push_back(io::number_option<O>(k + "ratio", DARKSLAM_FIELD(loop_detector.bow_nn_ratio), io::Interval{0, 1, true},
                                   "ratio test of the bag-of-words matches with a candidate"));
  t.push_back(io::integer_option<O>(k + "minBowMatches", DARKSLAM_FIELD(loop_detector.min_bow_matches), 3, kMany,
                                    "a candidate needs this many"));
  t.push_back(io::integer_option<O>(k + "minSim3Inliers", DARKSLAM_FIELD(loop_detector.min_sim3_inliers), 3, kMany,
                                    "Sim(3) RANSAC and refinement inliers"));
  t.push_back(io::number_option<O>(k + "searchRadius", DARKSLAM_FIELD(loop_detector.search_radius_px), io::above(0),
                                   "window for the loop's covisible points, times the level's scale"));
  t.push_back(io::integer_option<O>(k + "minMatches", DARKSLAM_FIELD(loop_detector.min_total_matches), 1, kMany,
                                    "matches in all a loop needs"));
  t.push_back(io::number_option<O>(k + "minCommonWordsRatio", DARKSLAM_FIELD(loop_detector.min_common_words_ratio),
                                   io::within(0, 1), "candidates share this share of the best one's common words"));
  t.push_back(io::number_option<O>(k + "sim3SearchRadius", DARKSLAM_FIELD(loop_detector.sim3_search_radius_px),
                                   io::above(0), "window of the Sim(3)-guided point search, times the level's scale"));
  t.push_back(io::number_option<O>(k + "guidedRatio", DARKSLAM_FIELD(loop_detector.guided_nn_ratio),
                                   io::Interval{0, 1, true}, "ratio test of the Sim(3)-guided searches (1: none)"));
  const std::string m = "DarkSLAM.mapMerging.";
  t.push_back(io::integer_option<O>(m + "covisiblesChecked", DARKSLAM_FIELD(merging.covisibles_checked), 0, kMany,
                                    "a place found in an earlier map is checked in this many of the keyframe's best neighbours ..."));
  t.push_back(io::integer_option<O>(m + "confirmations", DARKSLAM_FIELD(merging.confirmations), 1, kMany,
                                    "... and merged when this many confirm it ..."));
  t.push_back(io::integer_option<O>(m + "minMatches", DARKSLAM_FIELD(merging.min_matches), 1, kMany,
                                    "... each projecting this many of the earlier map's points onto its keypoints"));
  t.push_back(io::integer_option<O>(m + "consecutiveKeyframes", DARKSLAM_FIELD(merging.consecutive_keyframes), 1, kMany,
                                    "or merged when found on this many keyframes in a row"));
  t.push_back(io::choice_option<O>("DarkSLAM.ba.solver", DARKSLAM_FIELD(ba_solver),
                                   std::vector<std::pair<std::string, optimize::BaSolver>>{
                                       {"ceres", optimize::BaSolver::Ceres}, {"schur", optimize::BaSolver::Schur}},
                                   "every bundle adjustment's solver: our Schur-complement LM (faster, less memory; Ceres beyond 300 free poses) or Ceres"));
  t.push_back(io::integer_option<O>("DarkSLAM.finalBundleAdjustment", DARKSLAM_FIELD(final_ba_iterations), 0, kMany,
                                    "iterations of a global BA of every map when the run ends (0: none)"));
  t.push_back(io::flag_option<O>("DarkSLAM.refineFramePoses", DARKSLAM_FIELD(refine_frame_poses),
                                 "each tracked frame's pose refined against the final map"));
  t.push_back(io::integer_option<O>("DarkSLAM.refineFramePoses.maxObservations", DARKSLAM_FIELD(refine_max_observations),
                                    10, kMany, "matches kept per frame for that"));
  t.push_back(io::integer_option<O>("DarkSLAM.threads.backgroundNice", DARKSLAM_FIELD(background_thread_nice), 0, 19,
                                    "nice value the mapping, loop-closing and global-BA threads add to theirs (Linux), so tracking gets the cores first (0: same priority)"));
}

}  // namespace

SlamOptions SlamOptions::defaults() {
  SlamOptions o;
  // SLAM default: 3 candidates per quadtree node, strongest kept. On tum_fr1_rpy this gave all
  // seeds CR-T 1.0 and ATE 2.0-2.8 cm against 0.80-1.0 and 3.0-4.5 cm with ORB-SLAM2's one per
  // node (docs/benchmarks.md, "SLAM core"); spread-out weak corners do not survive fast rotation.
  o.extractor.quadtree_oversample = kDefaultQuadtreeOversample;
  // SLAM default: FAST thresholds above the measured noise (ORBextractor.noiseAware: 0 for
  // ORB-SLAM2's fixed pair). More F-RANSAC inliers on every benchmark level with every
  // enhancer tried, none fewer on well-lit frames (docs/benchmarks.md, "Noise-aware FAST thresholds").
  o.extractor.noise_aware = true;
  // ... with the fallback's floor of 3.5 sigma only in cells that noise explains (deviation
  // under 2 sigma: a signal deviation under sqrt(3) sigma), and 2 sigma in the others. Raised
  // to 3.5 sigma everywhere, the floor dropped the weak real corners of SCI's noisy fr1_rpy
  // frames, and 8 of 10 of those runs came out mirrored (docs/benchmarks.md, "The fallback's
  // floor in flat cells only").
  o.extractor.noise_flat_sigmas = 2.0;
  o.extractor.noise_structured_factor = 2.0;
  return o;
}

const io::OptionTable<SlamOptions>& SlamOptions::option_table() {
  static const io::OptionTable<O> table = [] {
    io::OptionTable<O> t;
    t.push_back(io::number_option<O>("Camera.fps", DARKSLAM_FIELD(frame_rate_hz), io::at_least(0),
                                     "Hz; keyframe spacing, and the keys in seconds count frames at this rate (0: the dataset's, else 30)"));
    io::append_nested(t, feature::OrbExtractorOptions::option_table(), "extractor.",
                      [](auto& o) -> auto& { return o.extractor; });
    add_init(t);
    add_tracking(t);
    add_relocalization(t);
    add_mapping(t);
    add_loops_and_ba(t);
    return t;
  }();
  return table;
}

SlamOptions SlamOptions::from(const io::Settings& s) {
  SlamOptions o = defaults();
  io::read_options(option_table(), s, o);
  if (!(o.frame_rate_hz > 0)) o.frame_rate_hz = defaults().frame_rate_hz;
  try {
    o.extractor.validate();  // the rules between keys (minThFAST at most iniThFAST, ...)
  } catch (const Error& e) {
    if (s.source().empty()) throw;
    fail("{}: {}", s.source().string(), e.what());
  }
  return o;
}

std::vector<std::string> SlamOptions::unknown_keys(const io::Settings& s) {
  std::vector<std::string> out;
  for (const std::string& key : s.keys()) {
    if (key.rfind("DarkSLAM.", 0) != 0 && key.rfind("ORBextractor.", 0) != 0) continue;
    const auto& t = option_table();
    if (std::any_of(t.begin(), t.end(), [&](const auto& r) { return r.key == key; })) continue;
    out.push_back(s.line(key) > 0 ? fmt::format("{}:{}: {}", s.source().string(), s.line(key), key) : key);
  }
  return out;
}

std::string SlamOptions::describe() const {
  return fmt::format("settings used (DarkSLAM.*, ORBextractor.*; `darkslam options` explains each):\n{}\n"
                     "command line: seed {}, mapping {}",
                     io::describe_options(option_table(), *this), seed,
                     local_mapping_thread ? "threaded" : "inline");
}

}  // namespace darkslam::slam
