#include "sim/motion_blur.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "common/error.h"

namespace darkslam::sim {

BlurSource parse_blur_source(const std::string& name) {
  if (name == "auto") return BlurSource::Auto;
  if (name == "poses") return BlurSource::Poses;
  if (name == "flow") return BlurSource::Flow;
  fail("unknown blur source '{}' (expected auto, poses or flow)", name);
}

std::string to_string(BlurSource source) {
  switch (source) {
    case BlurSource::Auto: return "auto";
    case BlurSource::Poses: return "poses";
    case BlurSource::Flow: return "flow";
  }
  return "?";
}

std::optional<SE3> interpolate_pose(const io::Trajectory& trajectory, int64_t t_ns) {
  if (trajectory.empty()) return std::nullopt;
  if (t_ns <= trajectory.front().t_ns) return trajectory.front().T_w_c;
  if (t_ns >= trajectory.back().t_ns) return trajectory.back().T_w_c;
  const auto after = std::lower_bound(trajectory.begin(), trajectory.end(), t_ns,
                                      [](const io::StampedPose& p, int64_t t) { return p.t_ns < t; });
  const auto before = after - 1;
  const double a = static_cast<double>(t_ns - before->t_ns) / static_cast<double>(after->t_ns - before->t_ns);
  const Quat q = before->T_w_c.quat().slerp(a, after->T_w_c.quat());
  const Vec3 t = (1.0 - a) * before->T_w_c.translation() + a * after->T_w_c.translation();
  return SE3(q, t);
}

std::vector<int64_t> sub_exposure_times(int64_t t_ns, double exposure_time_s, int n) {
  std::vector<int64_t> times;
  const double exposure_ns = exposure_time_s * 1e9;
  for (int j = 0; j < n; ++j) {
    const double offset = ((j + 0.5) / n - 0.5) * exposure_ns;
    times.push_back(t_ns + static_cast<int64_t>(std::llround(offset)));
  }
  return times;
}

int blur_samples_for(double max_displacement_px, double step_px) {
  const double n = std::ceil(max_displacement_px / step_px) + 1.0;
  return static_cast<int>(std::clamp(n, 1.0, 64.0));
}

RotationBlur::RotationBlur(const geometry::PinholeCamera& camera) : camera_(camera) {
  bearings_.create(camera.height(), camera.width(), CV_32FC3);
  for (int v = 0; v < camera.height(); ++v) {
    auto* row = bearings_.ptr<cv::Vec3f>(v);
    for (int u = 0; u < camera.width(); ++u) {
      const Vec3 b = camera_.unproject(Vec2(u, v));
      row[u] = cv::Vec3f(static_cast<float>(b.x()), static_cast<float>(b.y()), static_cast<float>(b.z()));
    }
  }
}

double RotationBlur::max_displacement_px(const Mat33& R_c_s) const {
  const int w = camera_.width() - 1, h = camera_.height() - 1;
  double worst = 0.0;
  for (const Vec2& px : {Vec2(0, 0), Vec2(w, 0), Vec2(0, h), Vec2(w, h), Vec2(w / 2.0, h / 2.0)}) {
    const Vec3 b = R_c_s * camera_.unproject(px);
    if (b.z() <= 1e-6) return 1e9;
    worst = std::max(worst, (camera_.project(b) - px).norm());
  }
  return worst;
}

cv::Mat RotationBlur::apply(const cv::Mat& linear, const std::vector<Mat33>& R_c_s) const {
  if (linear.size() != bearings_.size()) {
    fail("image is {}x{} but the intrinsics are for {}x{}", linear.cols, linear.rows, bearings_.cols, bearings_.rows);
  }
  cv::Mat sum = cv::Mat::zeros(linear.size(), CV_32FC1);
  cv::Mat map_x(linear.size(), CV_32FC1), map_y(linear.size(), CV_32FC1), warped;
  for (const Mat33& R : R_c_s) {
    // Pixel x of camera s sees bearing b_s; the frame's camera c sees it at project(R_c_s b_s).
    for (int v = 0; v < linear.rows; ++v) {
      const auto* b = bearings_.ptr<cv::Vec3f>(v);
      auto* mx = map_x.ptr<float>(v);
      auto* my = map_y.ptr<float>(v);
      for (int u = 0; u < linear.cols; ++u) {
        const Vec3 p = R * Vec3(b[u][0], b[u][1], b[u][2]);
        if (p.z() <= 1e-6) {
          mx[u] = my[u] = -1e6f;
          continue;
        }
        const Vec2 px = camera_.project(p);
        mx[u] = static_cast<float>(px.x());
        my[u] = static_cast<float>(px.y());
      }
    }
    // Outside the frame the nearest edge pixel stands in (the scene there is unknown).
    cv::remap(linear, warped, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    sum += warped;
  }
  return sum / static_cast<double>(R_c_s.size());
}

cv::Mat blur_by_flow(const cv::Mat& linear, const cv::Mat& flow_next, const cv::Mat& flow_prev,
                     const std::vector<double>& offsets) {
  if (flow_next.empty() && flow_prev.empty()) fail("flow motion blur needs at least one neighbouring frame");
  const cv::Mat next = flow_next.empty() ? cv::Mat(-flow_prev) : flow_next;
  const cv::Mat prev = flow_prev.empty() ? cv::Mat(-flow_next) : flow_prev;
  cv::Mat sum = cv::Mat::zeros(linear.size(), CV_32FC1);
  cv::Mat map_x(linear.size(), CV_32FC1), map_y(linear.size(), CV_32FC1), warped;
  for (const double offset : offsets) {
    // At time t + offset the content of pixel x has moved by |offset| * flow(x); sample back.
    const cv::Mat& flow = offset >= 0 ? next : prev;
    const float a = static_cast<float>(std::abs(offset));
    for (int v = 0; v < linear.rows; ++v) {
      const auto* f = flow.ptr<cv::Vec2f>(v);
      auto* mx = map_x.ptr<float>(v);
      auto* my = map_y.ptr<float>(v);
      for (int u = 0; u < linear.cols; ++u) {
        mx[u] = static_cast<float>(u) - a * f[u][0];
        my[u] = static_cast<float>(v) - a * f[u][1];
      }
    }
    cv::remap(linear, warped, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    sum += warped;
  }
  return sum / static_cast<double>(offsets.size());
}

cv::Mat dense_flow(const cv::Mat& from, const cv::Mat& to) {
  cv::Mat flow;
  cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_MEDIUM)->calc(from, to, flow);
  return flow;
}

}  // namespace darkslam::sim
