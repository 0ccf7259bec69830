// Correct Rate (CR), CR-T and C-ATE, as OpenLORIS-Scene's benchmark/evaluate.py defines them
// (Shi et al., "Are we ready for service robots? The OpenLORIS-Scene datasets for lifelong SLAM",
// ICRA 2020, sec. IV): after alignment an estimate is correct when its translation error is at
// most t and its orientation error at most o; each correct estimate earns
// min(max_pose_interval, time to the next scored estimate) (the last one: to tmax);
// CR = correct time / (tmax - first ground-truth time), CR-T = correct time / (tmax - first
// estimate time), tmax = max(last estimate time, last ground-truth time); C-ATE is the RMSE of
// the translation errors of the correct estimates.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>

#include "eval/metrics.h"
#include "io/trajectory.h"

namespace darkslam::eval {

struct TimeSpan {
  int64_t first_ns = 0;
  int64_t last_ns = 0;
};
// Throws darkslam::Error naming `what` for an empty trajectory.
TimeSpan time_span(const io::Trajectory& trajectory, const char* what);

struct CorrectRateOptions {
  double ate_threshold_m = 0.10;     // t (desk-scale sequences)
  double aoe_threshold_deg = 10.0;   // o
  double max_pose_interval_s = 1.0;  // longest time one correct pose can earn
};

struct CorrectRateResult {
  double cr = 0.0;
  double cr_t = 0.0;
  double correct_time_s = 0.0;
  double cr_span_s = 0.0;    // tmax - first ground-truth time
  double cr_t_span_s = 0.0;  // tmax - first estimate time
  size_t scored = 0;         // estimates with ground truth
  size_t correct = 0;
  std::optional<double> c_ate_rmse_m;    // none when no estimate is correct
  std::optional<double> c_aoe_rmse_deg;
};

// `errors`: the aligned estimates that have ground truth (sorted by time); `est` and `gt` the
// time spans of the whole estimate and of the (cropped) ground truth. No scored estimate gives
// CR = CR-T = 0. Throws darkslam::Error when tmax is not after the first ground-truth time.
CorrectRateResult correct_rate(const PoseErrors& errors, const TimeSpan& est, const TimeSpan& gt,
                               const CorrectRateOptions& options);

// Drops each pose identical to the previous one (a system repeating its last pose while lost),
// as evaluate.py does when reading; `dropped` counts them.
io::Trajectory drop_repeated_poses(const io::Trajectory& trajectory, size_t* dropped = nullptr);

}  // namespace darkslam::eval
