#include "eval/association.h"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "common/error.h"
#include "io/text.h"

namespace darkslam::eval {

AssocMode parse_assoc_mode(const std::string& name) {
  if (name == "nearest") return AssocMode::Nearest;
  if (name == "evo") return AssocMode::Evo;
  if (name == "interp") return AssocMode::Interp;
  fail("unknown association '{}' (expected nearest, evo or interp)", name);
}

std::string to_string(AssocMode mode) {
  switch (mode) {
    case AssocMode::Nearest: return "nearest";
    case AssocMode::Evo: return "evo";
    case AssocMode::Interp: return "interp";
  }
  return "?";
}

namespace {

int64_t seconds_to_ns(double s) { return static_cast<int64_t>(std::llround(s * 1e9)); }

// evo works on timestamps parsed from text into doubles and compares |t1 - t2| <= max_diff in
// double arithmetic; near the threshold that rounding decides. To pair exactly as evo does, the
// stamps are turned into the double nearest to their decimal text, as Python's float() does.
std::vector<double> evo_seconds(const io::Trajectory& traj) {
  std::vector<double> out;
  out.reserve(traj.size());
  for (const auto& p : traj) {
    const std::string text = io::format_seconds(p.t_ns);
    double s = 0.0;
    std::from_chars(text.data(), text.data() + text.size(), s);
    out.push_back(s);
  }
  return out;
}

// Index of the entry of sorted `stamps` nearest to t (the earlier one on ties), as numpy.argmin
// of |stamps - t| would pick it.
size_t nearest_index(const std::vector<double>& stamps, double t) {
  const auto it = std::lower_bound(stamps.begin(), stamps.end(), t);
  size_t j = static_cast<size_t>(it - stamps.begin());
  if (j == stamps.size()) return j - 1;
  // Equal stamps (possible after rounding to double): argmin takes the first of them.
  while (j > 0 && stamps[j - 1] == stamps[j]) --j;
  if (j > 0 && std::fabs(stamps[j - 1] - t) <= std::fabs(stamps[j] - t)) {
    --j;
    while (j > 0 && stamps[j - 1] == stamps[j]) --j;
  }
  return j;
}

void push(Association& a, int64_t t_ns, size_t est_index, const SE3& est, const SE3& gt) {
  a.t_ns.push_back(t_ns);
  a.est_index.push_back(est_index);
  a.T_w_c_est.push_back(est);
  a.T_w_c_gt.push_back(gt);
}

Association associate_nearest(const io::Trajectory& est, const io::Trajectory& gt, double max_diff_s) {
  Association a;
  const int64_t max_diff_ns = seconds_to_ns(max_diff_s);
  for (size_t i = 0; i < est.size(); ++i) {
    if (const auto j = io::nearest_pose(gt, est[i].t_ns, max_diff_ns)) {
      push(a, est[i].t_ns, i, est[i].T_w_c, gt[*j].T_w_c);
    }
  }
  return a;
}

Association associate_evo(const io::Trajectory& est, const io::Trajectory& gt, double max_diff_s) {
  Association a;
  if (est.empty() || gt.empty()) return a;
  const std::vector<double> est_s = evo_seconds(est);
  const std::vector<double> gt_s = evo_seconds(gt);
  // evo walks the shorter trajectory; with equal lengths the first one (the reference).
  const bool est_shorter = est.size() < gt.size();
  const std::vector<double>& short_s = est_shorter ? est_s : gt_s;
  const std::vector<double>& long_s = est_shorter ? gt_s : est_s;
  for (size_t i = 0; i < short_s.size(); ++i) {
    const size_t j = nearest_index(long_s, short_s[i]);
    if (!(std::fabs(long_s[j] - short_s[i]) <= max_diff_s)) continue;
    const size_t ie = est_shorter ? i : j;
    const size_t ig = est_shorter ? j : i;
    push(a, est_shorter ? est[ie].t_ns : gt[ig].t_ns, ie, est[ie].T_w_c, gt[ig].T_w_c);
  }
  return a;
}

Association associate_interp(const io::Trajectory& est, const io::Trajectory& gt, double max_gap_s) {
  Association a;
  const int64_t max_gap_ns = seconds_to_ns(max_gap_s);
  for (size_t i = 0; i < est.size(); ++i) {
    SE3 T_w_c_gt;
    if (interpolate_pose(gt, est[i].t_ns, max_gap_ns, T_w_c_gt)) push(a, est[i].t_ns, i, est[i].T_w_c, T_w_c_gt);
  }
  return a;
}

}  // namespace

bool interpolate_pose(const io::Trajectory& gt, int64_t t_ns, int64_t max_gap_ns, SE3& T_w_c) {
  if (gt.size() < 2 || t_ns < gt.front().t_ns || t_ns > gt.back().t_ns) return false;
  // The first bracket [k, k+1] with t_k <= t <= t_k+1, as OpenLORIS' search finds it.
  const auto it = std::lower_bound(gt.begin(), gt.end(), t_ns,
                                   [](const io::StampedPose& p, int64_t t) { return p.t_ns < t; });
  size_t k = static_cast<size_t>(it - gt.begin());
  k = k == 0 ? 0 : k - 1;
  const io::StampedPose& p1 = gt[k];
  const io::StampedPose& p2 = gt[k + 1];
  if (std::max(t_ns - p1.t_ns, p2.t_ns - t_ns) >= max_gap_ns) return false;
  // Ground truth may repeat a timestamp; a zero-length bracket means t is that sample.
  const double w2 = p2.t_ns == p1.t_ns ? 0.0
                                       : static_cast<double>(t_ns - p1.t_ns) / static_cast<double>(p2.t_ns - p1.t_ns);
  const Vec3 p = (1.0 - w2) * p1.T_w_c.translation() + w2 * p2.T_w_c.translation();
  const Quat q = p1.T_w_c.quat().slerp(w2, p2.T_w_c.quat());  // shortest arc
  T_w_c = SE3(q, p);
  return true;
}

Association associate(const io::Trajectory& est, const io::Trajectory& gt, const AssocOptions& options) {
  switch (options.mode) {
    case AssocMode::Nearest: return associate_nearest(est, gt, options.max_diff_s);
    case AssocMode::Evo: return associate_evo(est, gt, options.max_diff_s);
    case AssocMode::Interp: return associate_interp(est, gt, options.max_gap_s);
  }
  return {};
}

}  // namespace darkslam::eval
