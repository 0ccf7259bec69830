#include "sim/simulator.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <memory>
#include <optional>

#include <opencv2/core.hpp>

#include "common/error.h"
#include "common/progress.h"
#include "io/dataset_writer.h"

namespace darkslam::sim {

void SimulateOptions::validate() const {
  if (!std::isfinite(exposure) || exposure <= 0 || exposure > 100) fail("exposure factor must be within (0, 100]");
  if (blur_samples < 0 || blur_samples > 256) fail("blur samples must be within 0..256 (0: automatic)");
  sensor.validate();
}

std::string SimulateOptions::describe() const {
  std::string blur = "off";
  if (motion_blur) {
    blur = fmt::format("{} ({} samples)", to_string(blur_source),
                       blur_samples == 0 ? std::string("automatic") : std::to_string(blur_samples));
  }
  return fmt::format("exposure factor {}, seed {}, motion blur {}; sensor: {}", exposure, seed, blur, sensor.describe());
}

cv::Mat linearize(const cv::Mat& gray_u8) {
  CV_Assert(gray_u8.type() == CV_8UC1);
  cv::Mat lut(1, 256, CV_32FC1);
  for (int i = 0; i < 256; ++i) lut.at<float>(i) = static_cast<float>(srgb_to_linear(i));
  cv::Mat out;
  cv::LUT(gray_u8, lut, out);
  return out;
}

namespace {

// Per-sequence state of the motion blur.
class Blurrer {
 public:
  Blurrer(const io::Dataset& source, const SimulateOptions& options, double exposure_time_s)
      : options_(options), exposure_time_s_(exposure_time_s) {
    BlurSource s = options.blur_source;
    const bool have_poses = source.ground_truth() && !source.ground_truth()->empty() && source.camera();
    if (s == BlurSource::Poses && !have_poses) {
      fail("--blur-source poses needs ground truth and intrinsics (camera.yaml, sensor.yaml or calib.txt) in {}",
           source.root().string());
    }
    if (s == BlurSource::Auto) s = have_poses ? BlurSource::Poses : BlurSource::Flow;
    source_ = s;
    if (s == BlurSource::Poses) {
      io::CameraParams params = *source.camera();
      rotation_ = std::make_unique<RotationBlur>(geometry::PinholeCamera(params));
      ground_truth_ = &*source.ground_truth();
    }
  }

  BlurSource source() const { return source_; }
  size_t max_samples() const { return max_samples_; }

  cv::Mat apply(const cv::Mat& linear, const io::Frame* prev, const io::Frame& cur, const io::Frame* next) {
    return source_ == BlurSource::Poses ? by_poses(linear, cur) : by_flow(linear, prev, cur, next);
  }

 private:
  cv::Mat by_poses(const cv::Mat& linear, const io::Frame& cur) {
    const SE3 T_w_c = *interpolate_pose(*ground_truth_, cur.t_ns);
    auto rotations = [&](int n) {
      std::vector<Mat33> R_c_s;
      for (int64_t t : sub_exposure_times(cur.t_ns, exposure_time_s_, n)) {
        R_c_s.push_back(T_w_c.rotation().transpose() * interpolate_pose(*ground_truth_, t)->rotation());
      }
      return R_c_s;
    };
    int n = options_.blur_samples;
    if (n == 0) {
      // Displacement between the two ends of the exposure.
      const auto ends = rotations(2);
      n = blur_samples_for(rotation_->max_displacement_px(ends[0].transpose() * ends[1]));
    }
    max_samples_ = std::max(max_samples_, static_cast<size_t>(n));
    return rotation_->apply(linear, rotations(n));
  }

  cv::Mat by_flow(const cv::Mat& linear, const io::Frame* prev, const io::Frame& cur, const io::Frame* next) {
    cv::Mat flow_next, flow_prev;
    double dt_next = 0, dt_prev = 0;
    if (next) {
      flow_next = dense_flow(cur.image, next->image);
      dt_next = static_cast<double>(next->t_ns - cur.t_ns) * 1e-9;
    }
    if (prev) {
      flow_prev = dense_flow(cur.image, prev->image);
      dt_prev = static_cast<double>(cur.t_ns - prev->t_ns) * 1e-9;
    }
    if (!next && !prev) return linear;  // a one-frame sequence: nothing to tell the motion from
    if (!next) dt_next = dt_prev;
    if (!prev) dt_prev = dt_next;
    int n = options_.blur_samples;
    if (n == 0) {
      double max_flow = 0;
      for (const cv::Mat* f : {&flow_next, &flow_prev}) {
        if (f->empty()) continue;
        std::vector<cv::Mat> xy;
        cv::split(*f, xy);
        cv::Mat magnitude;
        cv::magnitude(xy[0], xy[1], magnitude);
        double lo, hi;
        cv::minMaxLoc(magnitude, &lo, &hi);
        max_flow = std::max(max_flow, hi / (f == &flow_next ? dt_next : dt_prev));  // px/s
      }
      n = blur_samples_for(max_flow * exposure_time_s_);
    }
    max_samples_ = std::max(max_samples_, static_cast<size_t>(n));
    std::vector<double> offsets;
    for (int j = 0; j < n; ++j) {
      const double tau = ((j + 0.5) / n - 0.5) * exposure_time_s_;
      offsets.push_back(tau >= 0 ? tau / dt_next : tau / dt_prev);
    }
    return blur_by_flow(linear, flow_next, flow_prev, offsets);
  }

  const SimulateOptions& options_;
  double exposure_time_s_;
  BlurSource source_ = BlurSource::Flow;
  std::unique_ptr<RotationBlur> rotation_;
  const io::Trajectory* ground_truth_ = nullptr;
  size_t max_samples_ = 0;
};

}  // namespace

SimulateReport simulate_dataset(io::Dataset& source, const std::filesystem::path& out_dir,
                                const SimulateOptions& options) {
  options.validate();
  source.rewind();
  std::optional<io::Frame> cur = source.next();
  if (!cur) fail("dataset {} has no frames", source.root().string());
  std::optional<io::Frame> next = source.next();
  std::optional<io::Frame> prev;
  if (cur->image.type() != CV_8UC1) fail("the simulator works on 8-bit gray frames (open the dataset as gray)");

  SimulateOptions opts = options;
  if (opts.sensor.exposure_time_s == 0) {
    // The longest exposure the frame rate allows, as a low-light camera would use.
    opts.sensor.exposure_time_s = next ? static_cast<double>(next->t_ns - cur->t_ns) * 1e-9 : 0.0;
  }
  if (opts.motion_blur && opts.sensor.exposure_time_s <= 0) {
    fail("motion blur needs an exposure time: give --exposure-time (the sequence has a single frame)");
  }
  spdlog::info("simulate: {}", opts.describe());

  const SensorModel sensor(opts.sensor, opts.seed, cur->image.size());
  std::unique_ptr<Blurrer> blurrer;
  if (opts.motion_blur) blurrer = std::make_unique<Blurrer>(source, opts, opts.sensor.exposure_time_s);
  io::DatasetWriter writer(source, out_dir);
  Progress progress("simulate", source.size(), opts.progress);

  SimulateReport report;
  report.exposure_time_s = opts.sensor.exposure_time_s;
  double sum_dn = 0.0;
  size_t pixels = 0;
  const double electrons_at_white = opts.exposure * opts.sensor.full_well_e;
  while (cur) {
    cv::Mat linear = linearize(cur->image);
    if (blurrer) linear = blurrer->apply(linear, prev ? &*prev : nullptr, *cur, next ? &*next : nullptr);
    cv::Mat signal_e = linear * electrons_at_white;
    const cv::Mat image = sensor.expose(signal_e, cur->index);
    writer.write(*cur, image);
    sum_dn += cv::sum(image)[0];
    pixels += image.total();
    ++report.frames;
    progress.update(report.frames);
    prev = std::move(cur);
    cur = std::move(next);
    next = source.next();
  }
  writer.finish();
  progress.finish();
  report.mean_dn = pixels ? sum_dn / static_cast<double>(pixels) : 0.0;
  report.blur = blurrer ? to_string(blurrer->source()) : "off";
  report.blur_samples_max = blurrer ? blurrer->max_samples() : 0;
  return report;
}

}  // namespace darkslam::sim
