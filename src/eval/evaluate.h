// Scoring one estimated trajectory against ground truth: ATE, AOE, RPE and Correct Rate.
//
// Pipeline (the definition the project's numbers use):
// 1. Ground truth outside the span of the sequence's frames is dropped (TUM ground truth starts
//    seconds before the first image; counting that as failure would cap CR well below 1).
// 2. ATE/AOE/RPE: association (options.assoc), alignment fitted on the matched pairs
//    (options.align), errors of the aligned estimate.
// 3. CR: repeated identical consecutive poses dropped, ground truth interpolated at every
//    estimate time (0.5 s bracket), an alignment of the same kind fitted on those pairs, then
//    correct_rate() on the aligned estimates, as OpenLORIS-Scene's evaluate.py.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>

#include "eval/alignment.h"
#include "eval/association.h"
#include "eval/correct_rate.h"
#include "eval/metrics.h"
#include "io/trajectory.h"

namespace darkslam::eval {

struct EvalOptions {
  AssocOptions assoc;
  AlignOptions align;
  RpeOptions rpe;
  CorrectRateOptions cr;
  double cr_max_gap_s = 0.5;        // CR association: bracketing ground truth within this
  std::optional<TimeSpan> frames;   // span of the sequence's frames; none: no cropping
};

struct EvalResult {
  size_t est_poses = 0;       // poses in the estimate
  size_t gt_poses = 0;        // ground-truth samples inside the frame span
  size_t gt_dropped = 0;      // ground-truth samples outside it
  size_t matched = 0;         // pairs of the ATE association
  Sim3 alignment;             // S_gt_est fitted for ATE/AOE/RPE
  PoseErrors errors;          // per matched pair
  ErrorStats ate_m;
  ErrorStats aoe_deg;
  RpeResult rpe;
  // Correct rate
  size_t cr_repeated_dropped = 0;
  size_t cr_matched = 0;      // estimates with interpolated ground truth
  Sim3 cr_alignment;
  CorrectRateResult cr;
};

// Throws darkslam::Error with a clear message for an empty trajectory, no overlap in time,
// fewer than 3 matched poses and degenerate geometry; results never hold NaN.
EvalResult evaluate(const io::Trajectory& est, const io::Trajectory& gt, const EvalOptions& options);

// Reads a trajectory to be scored: lines with NaN poses are skipped (counted in `nan_skipped`).
// Ground truth (`is_ground_truth`) may repeat a timestamp, as real mocap files do; an estimate
// may not. `format`: none detects it from the file. KITTI files take their timestamps from
// `kitti_times_ns` (the frames' times).
io::Trajectory read_trajectory_for_eval(const std::filesystem::path& file, std::optional<io::TrajectoryFormat> format,
                                        bool is_ground_truth, const std::vector<int64_t>* kitti_times_ns = nullptr,
                                        size_t* nan_skipped = nullptr);

// fit_alignment() on the positions (and orientations) of matched pairs.
Sim3 fit_alignment(const Association& pairs, const AlignOptions& options);

// Ground-truth samples inside `span` (both ends included).
io::Trajectory crop_to_span(const io::Trajectory& trajectory, const TimeSpan& span);

// The time span of a sequence's frames: from a text file whose content lines start with a
// timestamp in seconds (TUM rgb.txt, KITTI times.txt) ...
TimeSpan read_frame_span(const std::filesystem::path& timestamps_file);
// ... or from a dataset spec (io::open_dataset).
TimeSpan dataset_frame_span(const std::string& dataset_spec);
// Every frame timestamp of a dataset (for KITTI trajectories, which carry none).
std::vector<int64_t> dataset_frame_times(const std::string& dataset_spec);
std::vector<int64_t> read_frame_times(const std::filesystem::path& timestamps_file);

}  // namespace darkslam::eval
