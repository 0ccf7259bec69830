#include "slam/options.h"

#include <fmt/format.h>

#include "common/error.h"

namespace darkslam::slam {

SlamOptions SlamOptions::from(const io::Settings& s) {
  SlamOptions o;
  o.extractor = feature::OrbExtractorOptions::from(s);
  // A value out of range names the settings file that set it.
  const auto bad = [&s](const char* what) {
    if (s.source().empty()) fail("{}", what);
    fail("{}: {}", s.source().string(), what);
  };
  // SLAM default: 3 candidates per quadtree node, strongest kept. On tum_fr1_rpy this gave all
  // seeds CR-T 1.0 and ATE 2.0-2.8 cm against 0.80-1.0 and 3.0-4.5 cm with ORB-SLAM2's one per
  // node (docs/benchmarks.md, "SLAM core"); spread-out weak corners do not survive fast rotation.
  if (!s.has("ORBextractor.quadtreeOversample")) o.extractor.quadtree_oversample = kDefaultQuadtreeOversample;
  // SLAM default: FAST thresholds above the measured noise (ORBextractor.noiseAware: 0 for
  // ORB-SLAM2's fixed pair). More F-RANSAC inliers on every benchmark level with every
  // enhancer tried, none fewer on well-lit frames (docs/benchmarks.md, "Noise-aware FAST thresholds").
  if (!s.has("ORBextractor.noiseAware")) o.extractor.noise_aware = true;
  o.frame_rate_hz = s.number_or("Camera.fps", o.frame_rate_hz);
  if (!(o.frame_rate_hz > 0)) o.frame_rate_hz = 30.0;
  o.init_features_factor = s.integer_or("DarkSLAM.init.featuresFactor", o.init_features_factor);
  o.init_min_keypoints = s.integer_or("DarkSLAM.init.minKeypoints", o.init_min_keypoints);
  o.init_search_window = s.integer_or("DarkSLAM.init.searchWindow", o.init_search_window);
  o.init_max_frames = s.integer_or("DarkSLAM.init.maxFrames", o.init_max_frames);
  o.init_match_levels = s.integer_or("DarkSLAM.init.matchLevels", o.init_match_levels);
  if (o.init_match_levels < 0) bad("DarkSLAM.init.matchLevels must be at least 0 (0: every level, 1: the finest only)");
  o.init_min_map_points = s.integer_or("DarkSLAM.init.minMapPoints", o.init_min_map_points);
  o.two_view.min_parallax_deg = s.number_or("DarkSLAM.init.minParallaxDeg", o.two_view.min_parallax_deg);
  o.two_view.min_triangulated = s.integer_or("DarkSLAM.init.minTriangulated", o.two_view.min_triangulated);
  o.two_view.min_matches = s.integer_or("DarkSLAM.init.minMatches", o.two_view.min_matches);
  if (o.two_view.min_matches < 8) bad("DarkSLAM.init.minMatches must be at least 8 (the eight-point algorithm)");
  o.two_view.ransac_iterations = s.integer_or("DarkSLAM.init.ransacIterations", o.two_view.ransac_iterations);
  o.min_inliers_tracking = s.integer_or("DarkSLAM.tracking.minInliers", o.min_inliers_tracking);
  o.keyframe_ref_ratio = s.number_or("DarkSLAM.keyframe.refRatio", o.keyframe_ref_ratio);
  o.lost_seconds_before_new_map = s.number_or("DarkSLAM.tracking.lostSecondsBeforeNewMap", o.lost_seconds_before_new_map);
  if (!(o.lost_seconds_before_new_map >= 0)) bad("DarkSLAM.tracking.lostSecondsBeforeNewMap must be >= 0 seconds");
  const int relocalize = s.integer_or("DarkSLAM.tracking.relocalize", 1);
  if (relocalize != 0 && relocalize != 1) bad("DarkSLAM.tracking.relocalize must be 0 or 1");
  o.relocalize = relocalize == 1;
  o.relocalize_speed_factor = s.number_or("DarkSLAM.tracking.relocalizeSpeedFactor", o.relocalize_speed_factor);
  if (!(o.relocalize_speed_factor >= 0)) bad("DarkSLAM.tracking.relocalizeSpeedFactor must be >= 0 (0: no bound)");
  o.relocalize_min_match_share = s.number_or("DarkSLAM.tracking.relocalizeMinMatchShare", o.relocalize_min_match_share);
  if (!(o.relocalize_min_match_share >= 0 && o.relocalize_min_match_share <= 1))
    bad("DarkSLAM.tracking.relocalizeMinMatchShare must be within [0, 1] (0: no check)");
  o.local_ba_iterations = s.integer_or("DarkSLAM.mapping.baIterations", o.local_ba_iterations);
  o.triangulation_min_parallax_deg = s.number_or("DarkSLAM.mapping.minParallaxDeg", o.triangulation_min_parallax_deg);
  if (!(o.triangulation_min_parallax_deg >= 0 && o.triangulation_min_parallax_deg < 90))
    bad("DarkSLAM.mapping.minParallaxDeg must be within [0, 90) degrees");
  o.triangulation_nn_ratio = s.number_or("DarkSLAM.mapping.epipolarRatio", o.triangulation_nn_ratio);
  if (!(o.triangulation_nn_ratio > 0 && o.triangulation_nn_ratio <= 1))
    bad("DarkSLAM.mapping.epipolarRatio must be within (0, 1] (1: no test)");
  o.motion_wide_radius_px = s.number_or("DarkSLAM.tracking.wideRadius", o.motion_wide_radius_px);
  if (!(o.motion_wide_radius_px >= 0 && o.motion_wide_radius_px <= 500))
    bad("DarkSLAM.tracking.wideRadius must be within [0, 500] px (0: off)");
  o.vocabulary = s.string("DarkSLAM.vocabulary").value_or(o.vocabulary);
  const int loop_closing = s.integer_or("DarkSLAM.loopClosing", o.loop_closing ? 1 : 0);
  if (loop_closing != 0 && loop_closing != 1) bad("DarkSLAM.loopClosing must be 0 or 1");
  o.loop_closing = loop_closing == 1;
  o.global_ba_iterations = s.integer_or("DarkSLAM.loopClosing.globalBAIterations", o.global_ba_iterations);
  if (o.global_ba_iterations < 0) bad("DarkSLAM.loopClosing.globalBAIterations must be at least 0");
  o.loop_max_rotation_share = s.number_or("DarkSLAM.loopClosing.maxRotationShare", o.loop_max_rotation_share);
  if (!(o.loop_max_rotation_share >= 0)) bad("DarkSLAM.loopClosing.maxRotationShare must be at least 0 (0: no check)");
  const std::string solver = s.string("DarkSLAM.ba.solver").value_or("ceres");
  if (solver != "ceres" && solver != "schur") bad(fmt::format("DarkSLAM.ba.solver must be ceres or schur, got '{}'", solver).c_str());
  o.ba_solver = solver == "schur" ? optimize::BaSolver::Schur : optimize::BaSolver::Ceres;
  o.final_ba_iterations = s.integer_or("DarkSLAM.finalBundleAdjustment", o.final_ba_iterations);
  if (o.final_ba_iterations < 0) bad("DarkSLAM.finalBundleAdjustment must be at least 0 (iterations; 0: none)");
  const int refine = s.integer_or("DarkSLAM.refineFramePoses", o.refine_frame_poses ? 1 : 0);
  if (refine != 0 && refine != 1) bad("DarkSLAM.refineFramePoses must be 0 or 1");
  o.refine_frame_poses = refine == 1;
  o.refine_max_observations = s.integer_or("DarkSLAM.refineFramePoses.maxObservations", o.refine_max_observations);
  if (o.refine_max_observations < 10) bad("DarkSLAM.refineFramePoses.maxObservations must be at least 10");
  if (o.init_features_factor < 1) bad("DarkSLAM.init.featuresFactor must be at least 1");
  if (o.init_max_frames < 1) bad("DarkSLAM.init.maxFrames must be at least 1");
  if (o.keyframe_ref_ratio <= 0 || o.keyframe_ref_ratio > 1) bad("DarkSLAM.keyframe.refRatio must be in (0, 1]");
  if (o.two_view.ransac_iterations < 1) bad("DarkSLAM.init.ransacIterations must be at least 1");
  return o;
}

std::string SlamOptions::describe() const {
  return fmt::format(
      "{}\ninit: {}x features, frames with more than {} keypoints, matches for 5% of the reference's keypoints within [{}, {}] on {}, {} RANSAC iterations, {} deg of parallax for {} good points, up to {} map points after BA, window {} px, ref frame kept {} frames\n"
      "tracking: min inliers {} ({} before the local map), keyframe ref ratio {}, {} Hz, {}; lost: {}{}, a new map after {} s of usable frames; mapping: BA {} iterations, {} covisibles, min parallax {} deg, {}; seed {}\n"
      "vocabulary: {}; loop closing: {}, global BA {} iterations; final global BA: {}; final frame poses: {}; BA solver: {}",
      extractor.describe(), init_features_factor, init_min_keypoints, two_view.min_triangulated, two_view.min_matches,
      init_match_levels == 1 ? std::string("the finest level")
      : init_match_levels == 0
          ? std::string("the finest level, every level when it falls short")
          : fmt::format("the finest level, the finest {} levels when it falls short", init_match_levels),
      two_view.ransac_iterations, two_view.min_parallax_deg, two_view.min_triangulated, init_min_map_points,
      init_search_window, init_max_frames, min_inliers_tracking, min_inliers_motion, keyframe_ref_ratio, frame_rate_hz,
      motion_wide_radius_px > 0 ? fmt::format("prediction corrected in a {} px window", motion_wide_radius_px)
                                : std::string("constant-velocity prediction"),
      relocalize ? "relocalize" : "no relocalization",
      !relocalize ? std::string()
                  : (relocalize_speed_factor > 0
                         ? fmt::format(" where reachable ({}x the fastest speed of the last 5 s)", relocalize_speed_factor)
                         : std::string(" anywhere")) +
                        (relocalize_min_match_share > 0
                             ? fmt::format(", confirmed when the local map matches {}x as well as tracking did",
                                           relocalize_min_match_share)
                             : std::string()),
      lost_seconds_before_new_map, local_ba_iterations, covisible_for_triangulation, triangulation_min_parallax_deg,
      triangulation_nn_ratio < 1 ? fmt::format("epipolar ratio {}", triangulation_nn_ratio) : std::string("no epipolar ratio test"),
      seed,
      vocabulary.empty() ? std::string("the default (DARKSLAM_VOCAB, data/vocab)") : vocabulary,
      !loop_closing ? std::string("off")
                    : loop_max_rotation_share > 0
                          ? fmt::format("on (with a vocabulary), rotation corrections up to {}x the turn since the "
                                        "loop keyframe + {} deg",
                                        loop_max_rotation_share, kLoopTurnAllowanceDeg)
                          : std::string("on (with a vocabulary), any rotation correction"),
      global_ba_iterations,
      final_ba_iterations > 0 ? fmt::format("{} iterations", final_ba_iterations) : std::string("off"),
      refine_frame_poses ? fmt::format("refined against the final map (up to {} matches per frame)", refine_max_observations)
                         : "recomposed from reference keyframes",
      ba_solver == optimize::BaSolver::Schur ? "schur" : "ceres");
}

}  // namespace darkslam::slam
