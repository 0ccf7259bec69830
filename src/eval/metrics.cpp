#include "eval/metrics.h"

#include <cmath>

#include "common/error.h"
#include "common/stats.h"

namespace darkslam::eval {

ErrorStats error_stats(const std::vector<double>& values, const std::string& what) {
  if (values.empty()) fail("{}: no values to summarize", what);
  const Summary s = summarize(values);
  ErrorStats e;
  e.count = s.count;
  e.rmse = s.rmse;
  e.mean = s.mean;
  e.median = s.median;
  e.std = s.std;
  e.min = s.min;
  e.max = s.max;
  for (double v : values) e.sse += v * v;
  return e;
}

PoseErrors absolute_errors(const Association& pairs, const Sim3& S_gt_est) {
  PoseErrors e;
  e.t_ns = pairs.t_ns;
  e.trans_m.reserve(pairs.size());
  e.rot_deg.reserve(pairs.size());
  for (size_t i = 0; i < pairs.size(); ++i) {
    const SE3 T_w_c = S_gt_est.apply(pairs.T_w_c_est[i]);
    const SE3& T_w_c_gt = pairs.T_w_c_gt[i];
    e.trans_m.push_back((T_w_c.translation() - T_w_c_gt.translation()).norm());
    e.rot_deg.push_back(rotation_angle_deg(T_w_c_gt.rotation().transpose() * T_w_c.rotation()));
  }
  return e;
}

DeltaUnit parse_delta_unit(const std::string& name) {
  if (name == "frames" || name == "f") return DeltaUnit::Frames;
  if (name == "seconds" || name == "s") return DeltaUnit::Seconds;
  fail("unknown RPE delta unit '{}' (expected frames or seconds)", name);
}

std::string to_string(DeltaUnit unit) { return unit == DeltaUnit::Frames ? "frames" : "seconds"; }

std::vector<std::pair<size_t, size_t>> rpe_pairs(const std::vector<int64_t>& t_ns, const RpeOptions& options) {
  std::vector<std::pair<size_t, size_t>> out;
  if (!(options.delta > 0.0)) fail("RPE delta must be positive, got {}", options.delta);
  if (options.unit == DeltaUnit::Frames) {
    const double rounded = std::round(options.delta);
    if (std::fabs(rounded - options.delta) > 1e-9) fail("RPE delta in frames must be a whole number, got {}", options.delta);
    const size_t d = static_cast<size_t>(rounded);
    for (size_t i = 0; i + d < t_ns.size(); i += d) out.emplace_back(i, i + d);
  } else {
    const auto delta_ns = static_cast<int64_t>(std::llround(options.delta * 1e9));
    size_t i = 0;
    for (size_t j = 1; j < t_ns.size(); ++j) {
      if (t_ns[j] - t_ns[i] >= delta_ns) {
        out.emplace_back(i, j);
        i = j;
      }
    }
  }
  return out;
}

RpeResult relative_errors(const Association& pairs, const Sim3& S_gt_est, const RpeOptions& options) {
  RpeResult r;
  r.delta = options.delta;
  r.unit = options.unit;
  const auto index_pairs = rpe_pairs(pairs.t_ns, options);
  if (index_pairs.empty()) {
    fail("RPE: no pose pairs {} {} apart among the {} matched poses (use a smaller --delta)", options.delta,
         to_string(options.unit), pairs.size());
  }
  std::vector<double> trans, rot;
  for (const auto& [i, j] : index_pairs) {
    const SE3 P_i = S_gt_est.apply(pairs.T_w_c_est[i]);
    const SE3 P_j = S_gt_est.apply(pairs.T_w_c_est[j]);
    const SE3& Q_i = pairs.T_w_c_gt[i];
    const SE3& Q_j = pairs.T_w_c_gt[j];
    const SE3 E = (Q_i.inverse() * Q_j).inverse() * (P_i.inverse() * P_j);
    trans.push_back(E.translation().norm());
    rot.push_back(rotation_angle_deg(E.rotation()));
  }
  r.pairs = index_pairs.size();
  r.trans_m = error_stats(trans, "RPE translation");
  r.rot_deg = error_stats(rot, "RPE rotation");
  return r;
}

}  // namespace darkslam::eval
