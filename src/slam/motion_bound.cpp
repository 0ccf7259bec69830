#include "slam/motion_bound.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "slam/reference_pose.h"

namespace darkslam::slam {

namespace {

Vec3 centre(const SE3& T_c_w) { return T_c_w.inverse().translation(); }

double angle_between(const SE3& a, const SE3& b) { return Eigen::AngleAxisd(a.quat() * b.quat().inverse()).angle(); }

}  // namespace

void MotionBound::observe(int map_id, const map::KeyFramePtr& reference, const SE3& T_c_w, int64_t t_ns) {
  if (options_.speed_factor <= 0 || !reference) return;
  if (has_last_ && map_id != map_id_) reset();
  const auto max_gap_ns = static_cast<int64_t>(std::llround(options_.max_sample_gap_s * 1e9));
  if (has_last_ && t_ns > last_t_ns_ && t_ns - last_t_ns_ <= max_gap_ns) {
    const double dt = static_cast<double>(t_ns - last_t_ns_) * 1e-9;
    samples_.push_back({t_ns, (centre(T_c_w) - centre(last_T_c_w_)).norm() / dt, angle_between(T_c_w, last_T_c_w_) / dt});
  }
  const int64_t window_ns = static_cast<int64_t>(options_.window_s * 1e9);
  while (!samples_.empty() && samples_.front().t_ns < t_ns - window_ns) samples_.pop_front();
  has_last_ = true;
  map_id_ = map_id;
  reference_ = reference;
  T_c_r_ = T_c_w * reference->T_c_w().inverse();
  last_T_c_w_ = T_c_w;
  last_t_ns_ = t_ns;
}

void MotionBound::reset() {
  samples_.clear();
  has_last_ = false;
  reference_.reset();
}

double MotionBound::max_speed() const {
  double v = 0;
  for (const Sample& s : samples_) v = std::max(v, s.speed);
  return v;
}

double MotionBound::max_turn_rate() const {
  double w = 0;
  for (const Sample& s : samples_) w = std::max(w, s.turn_rate);
  return w;
}

std::string MotionBound::check(const map::MapGuard& lock, const map::Map& map, const SE3& T_c_w, int64_t t_ns) const {
  if (options_.speed_factor <= 0 || !has_last_ || map.id() != map_id_ || samples_.empty()) return {};
  // The last pose as the map holds it now (bundle adjustment and loops move its keyframe).
  const SE3 last = pose_from_reference(lock, map, *reference_, T_c_r_);
  const double dt = std::max(0.0, static_cast<double>(t_ns - last_t_ns_) * 1e-9);
  const double depth = std::max(0.0, reference_->median_depth());
  const double reach = options_.speed_factor * max_speed() * dt + options_.depth_share * depth;
  const double turn = options_.speed_factor * max_turn_rate() * dt + options_.min_angle_rad;
  const double moved = (centre(T_c_w) - centre(last)).norm();
  const double turned = angle_between(T_c_w, last);
  if (moved > reach) {
    return fmt::format("{:.2f} from the last pose {:.2f} s earlier, more than the {:.2f} reachable ({} x {:.2f} per s, "
                       "+ {} of the depth {:.2f}; map units)",
                       moved, dt, reach, options_.speed_factor, max_speed(), options_.depth_share, depth);
  }
  if (turned > turn) {
    return fmt::format("turned {:.0f} deg from the last pose {:.2f} s earlier, more than the {:.0f} deg reachable "
                       "({} x {:.0f} deg per s + {:.0f} deg)",
                       turned * 180 / M_PI, dt, turn * 180 / M_PI, options_.speed_factor,
                       max_turn_rate() * 180 / M_PI, options_.min_angle_rad * 180 / M_PI);
  }
  return {};
}

}  // namespace darkslam::slam
