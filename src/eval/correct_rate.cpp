#include "eval/correct_rate.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "io/text.h"

namespace darkslam::eval {

TimeSpan time_span(const io::Trajectory& trajectory, const char* what) {
  if (trajectory.empty()) fail("{} is empty", what);
  return {trajectory.front().t_ns, trajectory.back().t_ns};
}

CorrectRateResult correct_rate(const PoseErrors& errors, const TimeSpan& est, const TimeSpan& gt,
                               const CorrectRateOptions& options) {
  CorrectRateResult r;
  const int64_t t_max = std::max(est.last_ns, gt.last_ns);
  if (t_max <= gt.first_ns) {
    fail("correct rate: the time span is empty (ground truth starts at {} s, the last pose is at {} s)",
         io::format_seconds(gt.first_ns), io::format_seconds(t_max));
  }
  r.cr_span_s = io::ns_to_s(t_max - gt.first_ns);
  r.cr_t_span_s = io::ns_to_s(t_max - est.first_ns);
  r.scored = errors.size();
  if (errors.size() == 0) return r;

  auto is_correct = [&](size_t i) {
    return errors.trans_m[i] <= options.ate_threshold_m && std::fabs(errors.rot_deg[i]) <= options.aoe_threshold_deg;
  };
  double sq_trans = 0.0, sq_rot = 0.0;
  for (size_t i = 0; i < errors.size(); ++i) {
    if (!is_correct(i)) continue;
    ++r.correct;
    sq_trans += errors.trans_m[i] * errors.trans_m[i];
    sq_rot += errors.rot_deg[i] * errors.rot_deg[i];
    const int64_t next_ns = i + 1 < errors.size() ? errors.t_ns[i + 1] : t_max;
    if (next_ns > errors.t_ns[i]) {
      r.correct_time_s += std::min(options.max_pose_interval_s, io::ns_to_s(next_ns - errors.t_ns[i]));
    }
  }
  if (r.correct > 0) {
    r.c_ate_rmse_m = std::sqrt(sq_trans / static_cast<double>(r.correct));
    r.c_aoe_rmse_deg = std::sqrt(sq_rot / static_cast<double>(r.correct));
  }
  r.cr = r.correct_time_s / r.cr_span_s;
  r.cr_t = r.cr_t_span_s > 0.0 ? r.correct_time_s / r.cr_t_span_s : 0.0;
  return r;
}

io::Trajectory drop_repeated_poses(const io::Trajectory& trajectory, size_t* dropped) {
  io::Trajectory out;
  out.reserve(trajectory.size());
  size_t n = 0;
  for (const auto& p : trajectory) {
    if (!out.empty()) {
      const SE3& last = out.back().T_w_c;
      if (last.translation() == p.T_w_c.translation() && last.quat().coeffs() == p.T_w_c.quat().coeffs()) {
        ++n;
        continue;
      }
    }
    out.push_back(p);
  }
  if (dropped) *dropped = n;
  return out;
}

}  // namespace darkslam::eval
