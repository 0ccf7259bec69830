#include "sim/render_dataset.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <numbers>

#include <opencv2/core.hpp>

#include "common/error.h"
#include "common/progress.h"
#include "common/timer.h"
#include "io/atomic_file.h"
#include "io/text.h"
#include "io/trajectory.h"
#include "sim/camera_path.h"
#include "sim/renderer.h"
#include "sim/scene.h"

namespace fs = std::filesystem;

namespace darkslam::sim {

double PhotometricCamera::electrons_per_nit(double exposure_time_s_) const {
  const double pitch_m = pixel_pitch_um * 1e-6;
  return quantum_efficiency * std::numbers::pi / (4.0 * f_number * f_number) * photons_per_lux_s_m2 * pitch_m * pitch_m *
         exposure_time_s_;
}

const std::vector<LuxPreset>& lux_presets() {
  static const std::vector<LuxPreset> presets = {{"bright", 20.0}, {"shaded", 7.0}, {"semidark", 4.0}, {"dark", 1.0}};
  return presets;
}

double lux_preset(const std::string& name) {
  for (const auto& p : lux_presets())
    if (p.name == name) return p.lux;
  fail("unknown lux preset '{}' (expected bright, shaded, semidark or dark)", name);
}

void RenderOptions::validate() const {
  if (scene != "room") fail("unknown scene '{}' (expected room)", scene);
  if (trajectory != "rectangle") fail("unknown trajectory '{}' (expected rectangle)", trajectory);
  parse_gaze(gaze);
  if (laps < 1 || laps > 100) fail("--laps must be within 1..100");
  if (!(fps > 0 && fps <= 1000)) fail("--fps must be within (0, 1000] Hz");
  if (frames < 1 || frames > 1000000) fail("--frames must be within 1..1000000");
  if (blur_samples < 0 || blur_samples > 64) fail("--blur-samples must be within 0..64");
  if (!(lux >= 0 && lux <= 1e5)) fail("--lux must be within 0..100000 lx");
  if (!(camera.f_number > 0.5 && camera.f_number < 64)) fail("--f-number must be within 0.5..64");
  if (!(camera.exposure_time_s >= 0 && camera.exposure_time_s <= 10)) fail("--exposure-time must be within 0..10 s");
  if (!(camera.pixel_pitch_um > 0 && camera.quantum_efficiency > 0 && camera.quantum_efficiency <= 1)) {
    fail("pixel pitch must be > 0 um and quantum efficiency within (0, 1]");
  }
  sensor.validate();
}

std::string RenderOptions::describe() const {
  return fmt::format("scene {}, trajectory {} ({} laps, gaze {}), {} frames at {} Hz, {} lx, seed {}; camera f/{}, exposure {} s, "
                     "pixel {} um, QE {}, motion blur {}; sensor: {}",
                     scene, trajectory, laps, gaze, frames, fps, lux, seed, camera.f_number,
                     camera.exposure_time_s > 0 ? camera.exposure_time_s : 1.0 / fps, camera.pixel_pitch_um,
                     camera.quantum_efficiency,
                     blur_samples > 1 ? fmt::format("{} samples", blur_samples) : std::string("off"), sensor.describe());
}

io::CameraParams render_camera(double fps) {
  io::CameraParams c;
  c.fx = c.fy = 525.0;
  c.cx = 319.5;
  c.cy = 239.5;
  c.width = 640;
  c.height = 480;
  c.fps = fps;
  c.rgb = true;
  return c;
}

namespace {

std::string camera_yaml(const io::CameraParams& c) {
  return fmt::format(
      "%YAML:1.0\n"
      "# Camera of a sequence rendered by darkslam render: ideal pinhole, no distortion.\n"
      "# Keys follow the ORB-SLAM2 settings convention.\n"
      "Camera.fx: {:.6f}\nCamera.fy: {:.6f}\nCamera.cx: {:.6f}\nCamera.cy: {:.6f}\n"
      "Camera.k1: 0.0\nCamera.k2: 0.0\nCamera.p1: 0.0\nCamera.p2: 0.0\nCamera.k3: 0.0\n"
      "Camera.width: {}\nCamera.height: {}\nCamera.fps: {:.6f}\nCamera.RGB: 1\n"
      "ORBextractor.nFeatures: 1000\nORBextractor.scaleFactor: 1.2\nORBextractor.nLevels: 8\n"
      "ORBextractor.iniThFAST: 20\nORBextractor.minThFAST: 7\n",
      c.fx, c.fy, c.cx, c.cy, c.width, c.height, c.fps);
}

}  // namespace

RenderReport render_dataset(const fs::path& out_dir, const RenderOptions& options) {
  options.validate();
  Stopwatch clock;
  spdlog::info("render: {}", options.describe());
  Scene scene = make_scene(options.scene);
  RenderReport report;
  if (options.lux > 0) {
    scene.set_work_plane_illuminance(options.lux);
  } else {
    for (auto& l : scene.lights) l.intensity_cd = 0.0;
  }
  report.lamp_intensity_cd = scene.lights.front().intensity_cd;
  const io::CameraParams camera = render_camera(options.fps);
  const Renderer renderer(scene, camera);
  report.exposure_time_s = options.camera.exposure_time_s > 0 ? options.camera.exposure_time_s : 1.0 / options.fps;
  const SensorModel sensor(options.sensor, options.seed, cv::Size(camera.width, camera.height));

  // Electrons per nit for every pixel, with the natural vignetting cos^4 of the off-axis angle.
  cv::Mat electrons_per_nit(camera.height, camera.width, CV_32FC1);
  const double k = options.camera.electrons_per_nit(report.exposure_time_s);
  for (int v = 0; v < camera.height; ++v)
    for (int u = 0; u < camera.width; ++u) {
      const double x = (u - camera.cx) / camera.fx, y = (v - camera.cy) / camera.fy;
      const double cos2 = 1.0 / (1.0 + x * x + y * y);
      electrons_per_nit.at<float>(v, u) = static_cast<float>(k * cos2 * cos2);
    }

  // Poses at the frame times; they go through their text form first, so the file holds
  // exactly the poses the images were rendered from.
  std::vector<double> t_s;
  io::Trajectory trajectory;
  for (int i = 0; i < options.frames; ++i) {
    const int64_t t_ns = static_cast<int64_t>(std::llround(i * 1e9 / options.fps));
    t_s.push_back(static_cast<double>(t_ns) * 1e-9);
    trajectory.push_back({t_ns, SE3()});
  }
  const double duration_s = options.frames / options.fps;
  RectanglePath path;
  path.gaze = parse_gaze(options.gaze);
  const auto poses = rectangle_trajectory(path, t_s, duration_s, options.laps, options.seed);
  // Views over each exposure interval for the motion blur (the path is smooth in time).
  const int blur_n = options.blur_samples > 1 ? options.blur_samples : 0;
  std::vector<double> sub_t_s;
  for (double t : t_s)
    for (int j = 0; j < blur_n; ++j) sub_t_s.push_back(t + ((j + 0.5) / blur_n - 0.5) * report.exposure_time_s);
  const auto sub_poses = rectangle_trajectory(path, sub_t_s, duration_s, options.laps, options.seed);
  for (size_t i = 0; i < poses.size(); ++i) trajectory[i].T_w_c = poses[i];
  io::ensure_directory(out_dir / "rgb");
  io::write_trajectory(out_dir / "groundtruth.txt", trajectory, io::TrajectoryFormat::Tum);
  trajectory = io::read_trajectory(out_dir / "groundtruth.txt", io::TrajectoryFormat::Tum);
  io::write_text_atomic(out_dir / "camera.yaml", camera_yaml(camera));

  Progress progress("render", trajectory.size(), options.progress);
  std::string rgb = fmt::format("# color images\n# rendered by darkslam render: {}\n# timestamp filename\n",
                                options.describe());
  double sum_dn = 0.0;
  cv::Mat luminance, signal_e;
  for (size_t i = 0; i < trajectory.size(); ++i) {
    if (blur_n == 0) {
      renderer.render(trajectory[i].T_w_c, luminance);
    } else {
      cv::Mat view;
      luminance = cv::Mat::zeros(camera.height, camera.width, CV_32FC1);
      for (int j = 0; j < blur_n; ++j) {
        renderer.render(sub_poses[i * static_cast<size_t>(blur_n) + static_cast<size_t>(j)], view);
        luminance += view;
      }
      luminance /= blur_n;
    }
    cv::multiply(luminance, electrons_per_nit, signal_e);
    const cv::Mat image = sensor.expose(signal_e, i);
    const std::string rel = fmt::format("rgb/{:06d}.png", i);
    io::write_image_atomic(out_dir / rel, image);
    rgb += fmt::format("{} {}\n", io::format_seconds(trajectory[i].t_ns), rel);
    sum_dn += cv::mean(image)[0];
    ++report.frames;
    progress.update(report.frames);
  }
  io::write_text_atomic(out_dir / "rgb.txt", rgb);  // last: the sequence is complete
  progress.finish();
  report.mean_dn = sum_dn / static_cast<double>(report.frames);
  report.seconds = clock.elapsed_s();
  return report;
}

}  // namespace darkslam::sim
