#include "eval/evaluate.h"

#include <algorithm>

#include "common/error.h"
#include "io/dataset.h"
#include "io/text.h"

namespace fs = std::filesystem;

namespace darkslam::eval {

Sim3 fit_alignment(const Association& pairs, const AlignOptions& options) {
  std::vector<Vec3> p_est, p_gt;
  std::vector<Mat33> R_est, R_gt;
  p_est.reserve(pairs.size());
  p_gt.reserve(pairs.size());
  for (size_t i = 0; i < pairs.size(); ++i) {
    p_est.push_back(pairs.T_w_c_est[i].translation());
    p_gt.push_back(pairs.T_w_c_gt[i].translation());
    if (options.rotation == RotationSource::Orientations) {
      R_est.push_back(pairs.T_w_c_est[i].rotation());
      R_gt.push_back(pairs.T_w_c_gt[i].rotation());
    }
  }
  return fit_alignment(p_est, p_gt, R_est, R_gt, options);
}

namespace {

std::string span_text(const io::Trajectory& t) {
  return fmt::format("{} .. {} s", io::format_seconds(t.front().t_ns), io::format_seconds(t.back().t_ns));
}

}  // namespace

io::Trajectory crop_to_span(const io::Trajectory& trajectory, const TimeSpan& span) {
  io::Trajectory out;
  for (const auto& p : trajectory) {
    if (p.t_ns >= span.first_ns && p.t_ns <= span.last_ns) out.push_back(p);
  }
  return out;
}

EvalResult evaluate(const io::Trajectory& est, const io::Trajectory& gt_all, const EvalOptions& options) {
  if (est.empty()) fail("the estimated trajectory is empty");
  if (gt_all.empty()) fail("the ground-truth trajectory is empty");
  EvalResult r;
  io::Trajectory gt = gt_all;
  if (options.frames) {
    gt = crop_to_span(gt_all, *options.frames);
    r.gt_dropped = gt_all.size() - gt.size();
    if (gt.empty()) {
      fail("no ground truth inside the frames' time span {} .. {} s (ground truth covers {})",
           io::format_seconds(options.frames->first_ns), io::format_seconds(options.frames->last_ns),
           span_text(gt_all));
    }
  }
  r.est_poses = est.size();
  r.gt_poses = gt.size();

  // ATE, AOE, RPE
  const Association pairs = associate(est, gt, options.assoc);
  if (pairs.empty()) {
    fail("no estimated pose has ground truth ({} association{}): the estimate covers {}, the ground "
         "truth {}", to_string(options.assoc.mode),
         options.assoc.mode == AssocMode::Interp ? fmt::format(", bracket {} s", options.assoc.max_gap_s)
                                                 : fmt::format(" within {} s", options.assoc.max_diff_s),
         span_text(est), span_text(gt));
  }
  r.matched = pairs.size();
  r.alignment = fit_alignment(pairs, options.align);
  r.errors = absolute_errors(pairs, r.alignment);
  r.ate_m = error_stats(r.errors.trans_m, "ATE");
  r.aoe_deg = error_stats(r.errors.rot_deg, "AOE");
  r.rpe = relative_errors(pairs, r.alignment, options.rpe);

  // Correct rate, on its own association and alignment (OpenLORIS' evaluate.py).
  const io::Trajectory est_cr = drop_repeated_poses(est, &r.cr_repeated_dropped);
  const io::Trajectory gt_cr = drop_repeated_poses(gt);
  AssocOptions interp;
  interp.mode = AssocMode::Interp;
  interp.max_gap_s = options.cr_max_gap_s;
  const Association cr_pairs = associate(est_cr, gt_cr, interp);
  r.cr_matched = cr_pairs.size();
  if (cr_pairs.size() < 3) {
    fail("correct rate: only {} estimated poses have interpolated ground truth (both neighbouring "
         "samples within {} s); at least 3 are needed for the alignment", cr_pairs.size(), options.cr_max_gap_s);
  }
  r.cr_alignment = fit_alignment(cr_pairs, options.align);
  r.cr = correct_rate(absolute_errors(cr_pairs, r.cr_alignment), time_span(est_cr, "estimate"),
                      time_span(gt_cr, "ground truth"), options.cr);
  return r;
}

io::Trajectory read_trajectory_for_eval(const fs::path& file, std::optional<io::TrajectoryFormat> format,
                                        bool is_ground_truth, const std::vector<int64_t>* kitti_times_ns,
                                        size_t* nan_skipped) {
  io::TrajectoryReadOptions options;
  options.kitti_times_ns = kitti_times_ns;
  options.skip_nan_poses = true;
  options.allow_equal_timestamps = is_ground_truth;
  io::TrajectoryReadInfo info;
  io::Trajectory t = io::read_trajectory(file, format ? *format : io::detect_trajectory_format(file), options, &info);
  if (nan_skipped) *nan_skipped = info.nan_poses_skipped;
  return t;
}

std::vector<int64_t> read_frame_times(const fs::path& timestamps_file) {
  io::LineReader reader(timestamps_file);
  std::vector<int64_t> times;
  std::string line;
  while (reader.next(line)) {
    const auto fields = io::LineReader::split(line, false);
    const int64_t t_ns = reader.to_seconds_ns(fields.at(0), "frame timestamp");
    if (!times.empty() && t_ns <= times.back()) reader.fail("frame timestamps must increase");
    times.push_back(t_ns);
  }
  if (times.empty()) fail("{}: no frame timestamps", timestamps_file.string());
  return times;
}

TimeSpan read_frame_span(const fs::path& timestamps_file) {
  const auto times = read_frame_times(timestamps_file);
  return {times.front(), times.back()};
}

std::vector<int64_t> dataset_frame_times(const std::string& dataset_spec) {
  const auto dataset = io::open_dataset(dataset_spec);
  std::vector<int64_t> times;
  if (const auto* list = dynamic_cast<const io::ImageListDataset*>(dataset.get())) {
    for (const auto& e : list->entries()) times.push_back(e.t_ns);
  } else {
    while (const auto frame = dataset->next()) times.push_back(frame->t_ns);  // video: decode
  }
  if (times.empty()) fail("dataset {} has no frames", dataset_spec);
  return times;
}

TimeSpan dataset_frame_span(const std::string& dataset_spec) {
  const auto times = dataset_frame_times(dataset_spec);
  return {times.front(), times.back()};
}

}  // namespace darkslam::eval
