// The renderer: ground truth consistency, photometry, determinism, light levels, the layout it
// writes and its error handling.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/error.h"
#include "io/dataset.h"
#include "io/settings.h"
#include "sim/camera_path.h"
#include "sim/render_dataset.h"
#include "sim/renderer.h"
#include "sim/scene.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace darkslam;
using namespace darkslam::sim;
using darkslam::test::run_command;

namespace {

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Renders with the CLI into a fresh folder under the build tree; returns it.
fs::path rendered(const std::string& name, const std::string& options) {
  const fs::path out = test::binary_dir() / "test-data" / ("render-" + name);
  fs::remove_all(out);
  const auto r = run_command(fmt::format("{} render --out {} --quiet {}", test::darkslam_exe().string(), out.string(), options));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return out;
}

double mean_dn(const fs::path& dir) {
  auto d = io::open_dataset(dir.string());
  double sum = 0;
  size_t n = 0;
  while (auto f = d->next()) sum += cv::mean(f->image)[0], ++n;
  return n ? sum / static_cast<double>(n) : 0.0;
}

}  // namespace

// Checkerboard corners of known 3D position, projected with the written poses and intrinsics,
// land on the corners found in the written images (sub-pixel refinement) within 0.5 px.
TEST(RenderGroundTruth, KnownCornersReprojectOntoTheImageWithinHalfAPixel) {
  const fs::path out = rendered("gt", "--frames 80 --laps 1 --preset bright --noise-free --seed 3");
  auto dataset = io::open_dataset(out.string());
  ASSERT_TRUE(dataset->ground_truth());
  ASSERT_TRUE(dataset->camera());
  const io::CameraParams cam = *dataset->camera();
  const io::Trajectory& gt = *dataset->ground_truth();
  const Scene scene = make_room_scene();
  ASSERT_GT(scene.landmarks.size(), 150u);

  std::vector<double> errors;
  size_t frames_with_corners = 0;
  while (auto frame = dataset->next()) {
    ASSERT_EQ(gt[frame->index].t_ns, frame->t_ns);
    const SE3& T_w_c = gt[frame->index].T_w_c;
    const SE3 T_c_w = T_w_c.inverse();
    size_t corners = 0;
    for (const Landmark& lm : scene.landmarks) {
      const Vec3 p_c = T_c_w * lm.position_w;
      if (p_c.z() < 0.3) continue;
      auto project = [&](const Vec3& q_w) {
        const Vec3 q_c = T_c_w * q_w;
        return Vec2(cam.fx * q_c.x() / q_c.z() + cam.cx, cam.fy * q_c.y() / q_c.z() + cam.cy);
      };
      const Vec2 px = project(lm.position_w);
      if (px.x() < 15 || px.y() < 15 || px.x() > cam.width - 16 || px.y() > cam.height - 16) continue;
      // Visible: the first surface along the ray is the corner's own.
      auto visible = [&](const Vec3& q_w) {
        const auto hit = scene.raycast({T_w_c.translation(), q_w - T_w_c.translation()});
        return hit && std::abs(hit->t - 1.0) < 1e-6 ? hit->face : -1;
      };
      const int face_index = visible(lm.position_w);
      if (face_index < 0) continue;
      const Face& face = scene.faces[static_cast<size_t>(face_index)];
      // ... and so are the four cells around it (no occluding edge in the refinement window).
      bool clear = true;
      for (double su : {-0.8, 0.8})
        for (double sv : {-0.8, 0.8}) {
          Vec3 q = lm.position_w;
          q[face.u_axis()] += su * lm.cell_m;
          q[face.v_axis()] += sv * lm.cell_m;
          clear = clear && visible(q) == face_index;
        }
      if (!clear) continue;
      // The chart's cells as seen (foreshortened): cornerSubPix needs its window inside one cell.
      double cell_px = 1e9;
      for (int axis : {face.u_axis(), face.v_axis()}) {
        for (double sign : {-1.0, 1.0}) {
          Vec3 q = lm.position_w;
          q[axis] += sign * lm.cell_m;
          cell_px = std::min(cell_px, (project(q) - px).norm());
        }
      }
      if (cell_px < 8.0) continue;
      // Start the refinement away from the answer, so that it has to find the corner itself.
      const cv::Point2f projected(static_cast<float>(px.x()), static_cast<float>(px.y()));
      std::vector<cv::Point2f> found = {projected + cv::Point2f(1.3f, -1.1f)};
      const int half = std::clamp(static_cast<int>(cell_px / 2) - 1, 3, 6);
      cv::cornerSubPix(frame->image, found, cv::Size(half, half), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
      errors.push_back(cv::norm(found[0] - projected));
      ++corners;
    }
    frames_with_corners += corners > 0;
  }
  ASSERT_GE(frames_with_corners, 10u);
  ASSERT_GE(errors.size(), 200u);
  std::sort(errors.begin(), errors.end());
  const double median = errors[errors.size() / 2];
  const double p99 = errors[errors.size() * 99 / 100];
  EXPECT_LT(median, 0.1) << errors.size() << " corners";
  EXPECT_LT(errors.back(), 0.5) << errors.size() << " corners, p99 " << p99;
  std::printf("%zu corners in %zu frames: median %.3f px, p99 %.3f px, max %.3f px\n", errors.size(),
              frames_with_corners, median, p99, errors.back());
}

TEST(RenderCli, WritesATumDatasetWithCameraAndExactTimestamps) {
  const fs::path out = rendered("layout", "--frames 7 --fps 30 --laps 1");
  for (const char* f : {"rgb.txt", "groundtruth.txt", "camera.yaml"}) EXPECT_TRUE(fs::exists(out / f)) << f;
  auto dataset = io::open_dataset(out.string());
  EXPECT_EQ(dataset->kind(), io::DatasetKind::Tum);
  ASSERT_EQ(dataset->size(), 7u);
  ASSERT_TRUE(dataset->ground_truth());
  ASSERT_EQ(dataset->ground_truth()->size(), 7u);
  const auto settings = io::Settings::load(out / "camera.yaml");
  const auto cam = settings.camera();
  ASSERT_TRUE(cam);
  EXPECT_EQ(cam->fx, 525.0);
  EXPECT_EQ(cam->cx, 319.5);
  EXPECT_EQ(cam->width, 640);
  EXPECT_EQ(cam->height, 480);
  EXPECT_EQ(cam->fps, 30.0);
  EXPECT_EQ(cam->k1, 0.0);
  EXPECT_EQ(settings.integer("ORBextractor.nFeatures"), 1000);
  size_t i = 0;
  while (auto f = dataset->next()) {
    EXPECT_EQ(f->t_ns, std::llround(i * 1e9 / 30.0));
    EXPECT_EQ((*dataset->ground_truth())[i].t_ns, f->t_ns);
    EXPECT_EQ(f->image.size(), cv::Size(640, 480));
    EXPECT_EQ(f->image.type(), CV_8UC1);
    ++i;
  }
}

TEST(RenderCli, SameSeedGivesIdenticalOutputAndAnotherSeedDifferent) {
  const fs::path a = rendered("seed-a", "--frames 4 --preset dark --seed 9");
  const fs::path b = rendered("seed-b", "--frames 4 --preset dark --seed 9");
  const fs::path c = rendered("seed-c", "--frames 4 --preset dark --seed 10");
  for (const std::string rel : {"rgb.txt", "groundtruth.txt", "camera.yaml", "rgb/000000.png", "rgb/000003.png"}) {
    EXPECT_EQ(read_text(a / rel), read_text(b / rel)) << rel;
  }
  EXPECT_NE(read_text(a / "rgb/000002.png"), read_text(c / "rgb/000002.png"));      // sensor noise
  EXPECT_NE(read_text(a / "groundtruth.txt"), read_text(c / "groundtruth.txt"));    // hand-held shake
}

// Brightness follows the light: ordered by preset and proportional to lux (linear output,
// read noise small against the signal).
TEST(RenderCli, LuxPresetsAreOrderedInMeanBrightness) {
  std::vector<double> means;
  for (const char* preset : {"bright", "shaded", "semidark", "dark"}) {
    means.push_back(mean_dn(rendered(std::string("lux-") + preset, fmt::format("--frames 3 --preset {}", preset))));
  }
  for (size_t k = 1; k < means.size(); ++k) EXPECT_LT(means[k], means[k - 1]) << k;
  EXPECT_NEAR(means[1] / means[3], 7.0, 0.35) << "shaded/dark";   // 7 lx against 1 lx
  EXPECT_NEAR(means[2] / means[3], 4.0, 0.2) << "semidark/dark";  // 4 lx against 1 lx
  EXPECT_GT(means[3], 1.0);
  EXPECT_LT(mean_dn(rendered("lux-zero", "--frames 2 --lux 0")), 0.05);  // only read noise: rounds to 0
}

// Motion blur integrates the moving view over the exposure: it keeps the light and removes detail.
TEST(RenderCli, MotionBlurSmoothsTheImageAndKeepsItsBrightness) {
  // 3 frames a lap at 1 Hz: 3.5 m/s, so a 0.1 s exposure moves the camera by 35 cm.
  const std::string common = "--frames 3 --fps 1 --laps 1 --noise-free --exposure-time 0.1 --lux 10";
  const fs::path sharp = rendered("blur-off", common);
  const fs::path blurred = rendered("blur-on", common + " --blur-samples 12");
  auto gradient_energy = [](const fs::path& dir) {
    auto d = io::open_dataset(dir.string());
    double sum = 0;
    while (auto f = d->next()) {
      cv::Mat gx, gy;
      cv::Sobel(f->image, gx, CV_32F, 1, 0);
      cv::Sobel(f->image, gy, CV_32F, 0, 1);
      sum += cv::norm(gx, cv::NORM_L2SQR) + cv::norm(gy, cv::NORM_L2SQR);
    }
    return sum;
  };
  EXPECT_LT(gradient_energy(blurred), 0.7 * gradient_energy(sharp));
  EXPECT_NEAR(mean_dn(blurred) / mean_dn(sharp), 1.0, 0.05);
  EXPECT_EQ(read_text(sharp / "groundtruth.txt"), read_text(blurred / "groundtruth.txt"));  // mid-exposure poses
}

TEST(RenderCli, RejectsBadParametersWithClearMessages) {
  test::TempDir tmp;
  const std::string out = (tmp / "out").string();
  test::write_file(tmp / "file", "x");
  struct Case {
    std::string args;
    int exit_code;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"--frames 3", 2, "--out"},
      {fmt::format("--out {} --frames 0", out), 2, "--frames"},
      {fmt::format("--out {} --fps -5", out), 2, "--fps"},
      {fmt::format("--out {} --lux -1", out), 2, "--lux"},
      {fmt::format("--out {} --scene castle", out), 2, "castle"},
      {fmt::format("--out {} --trajectory circle", out), 2, "circle"},
      {fmt::format("--out {} --preset dusk", out), 2, "dusk"},
      {fmt::format("--out {} --preset dark --lux 3", out), 2, "excludes"},
      {fmt::format("--out {} --laps 0", out), 2, "--laps"},
      {fmt::format("--out {} --gaze up", out), 2, "--gaze"},
      {fmt::format("--out {} --blur-samples 100", out), 2, "--blur-samples"},
      {fmt::format("--out {} --frames 2", (tmp / "file").string()), 1, "cannot create directory"},
  };
  for (const auto& c : cases) {
    const auto r = run_command(test::darkslam_exe().string() + " render " + c.args);
    EXPECT_EQ(r.exit_code, c.exit_code) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.args << "\n" << r.output;
  }
}

TEST(RectangleTrajectory, LapsRetraceThePathSmoothly) {
  const int frames = 400;
  std::vector<double> t;
  for (int i = 0; i < frames; ++i) t.push_back(i / 20.0);
  const RectanglePath path;
  const auto poses = rectangle_trajectory(path, t, frames / 20.0, 2, 1);
  double max_lap_gap = 0, max_step_m = 0, max_turn_deg = 0;
  for (int i = 0; i < frames; ++i) {
    if (i + frames / 2 < frames) {
      max_lap_gap = std::max(max_lap_gap, (poses[i].translation() - poses[i + frames / 2].translation()).norm());
    }
    if (i > 0) {
      max_step_m = std::max(max_step_m, (poses[i].translation() - poses[i - 1].translation()).norm());
      max_turn_deg = std::max(max_turn_deg, Eigen::AngleAxisd(poses[i - 1].quat().conjugate() * poses[i].quat()).angle() * 180 / M_PI);
    }
  }
  EXPECT_LT(max_lap_gap, 0.06);  // the same path each lap, up to the walking bob and sway
  EXPECT_LT(max_step_m, 0.08);   // 10.5 m a lap in 10 s: 5 cm a frame
  EXPECT_LT(max_turn_deg, 4.0);
  EXPECT_GT(max_turn_deg, 0.5);
  // The path is a rectangle with rounded corners, walked at its height.
  EXPECT_NEAR(path.position(0).y(), -1.2, 1e-12);
  EXPECT_NEAR(path.position(path.perimeter_m() / 4).x(), 1.6, 0.3);
  EXPECT_NEAR((path.position(path.perimeter_m()) - path.position(0)).norm(), 0.0, 1e-9);
  for (double s = 0; s < path.perimeter_m(); s += 0.05) {
    const Vec3 p = path.position(s);
    EXPECT_LE(std::abs(p.x()), 1.6 + 1e-9);
    EXPECT_LE(std::abs(p.y()), 1.2 + 1e-9);
    EXPECT_NEAR((path.position(s + 0.01) - p).norm(), 0.01, 1e-4) << s;  // unit speed, continuous
  }
}

// The optical axis (camera z in the world) points at the table, along the path or out of it.
TEST(RectangleTrajectory, GazeSetsWhereTheCameraLooks) {
  EXPECT_EQ(parse_gaze("forward"), Gaze::Forward);
  EXPECT_THROW(parse_gaze("up"), Error);
  std::vector<double> t;
  for (int i = 0; i < 200; ++i) t.push_back(i / 20.0);
  for (Gaze gaze : {Gaze::Centre, Gaze::Forward, Gaze::Outward}) {
    RectanglePath path;
    path.gaze = gaze;
    const auto poses = rectangle_trajectory(path, t, 10.0, 1, 3);
    double min_cos = 1.0;
    for (size_t i = 0; i < t.size(); ++i) {
      const double s = path.perimeter_m() * t[i] / 10.0;
      const Vec3 p = path.position(s), ahead = path.tangent(s);
      Vec3 expected = gaze == Gaze::Forward ? ahead : gaze == Gaze::Outward ? Vec3(ahead.y(), -ahead.x(), 0.0)
                                                                             : Vec3(path.target_w - p);
      expected.z() = 0;
      Vec3 axis = poses[i].rotation().col(2);
      axis.z() = 0;
      min_cos = std::min(min_cos, axis.normalized().dot(expected.normalized()));
      // Outward is away from the room's centre (counter-clockwise path: on the right).
      if (gaze == Gaze::Outward) {
        EXPECT_GT(axis.dot(Vec3(p.x(), p.y(), 0.0)), 0.0) << s;
      }
    }
    // Within the gaze wander and hand-held shake (a few degrees), never off by more than 20.
    EXPECT_GT(min_cos, std::cos(20.0 * M_PI / 180.0)) << to_string(gaze);
  }
}

TEST(Scene, LampsFollowTheInverseSquareLawAndSetTheWorkPlaneIlluminance) {
  Scene scene = make_room_scene();
  scene.set_work_plane_illuminance(7.0);
  EXPECT_NEAR(scene.work_plane_illuminance(), 7.0, 1e-9);
  Scene one;
  one.lights.push_back({Vec3(0, 0, 2), 10.0});
  EXPECT_NEAR(one.direct_illuminance(Vec3(0, 0, 1), Vec3::UnitZ()), 10.0, 1e-12);  // 10 cd at 1 m
  EXPECT_NEAR(one.direct_illuminance(Vec3(0, 0, 0), Vec3::UnitZ()), 2.5, 1e-12);   // at 2 m
  EXPECT_NEAR(one.direct_illuminance(Vec3(1, 0, 1), Vec3::UnitZ()), 10.0 / 2 * std::cos(M_PI / 4), 1e-12);
  EXPECT_EQ(one.direct_illuminance(Vec3(0, 0, 1), -Vec3::UnitZ()), 0.0);  // facing away
}

// A pixel's value is the photometric chain applied to the surface it sees: L = rho E / pi.
TEST(Renderer, PixelLuminanceIsReflectanceTimesIlluminanceOverPi) {
  Scene scene = make_room_scene();
  scene.set_work_plane_illuminance(10.0);
  const io::CameraParams cam = render_camera(20.0);
  const Renderer renderer(scene, cam);
  const SE3 T_w_c(look_at(Vec3(0, -1.2, 1.35), Vec3(0, 2.5, 1.3)), Vec3(0, -1.2, 1.35));  // facing the north wall
  cv::Mat luminance, depth;
  renderer.render(T_w_c, luminance, &depth);
  int checked = 0;
  for (const cv::Point px : {cv::Point(320, 100), cv::Point(100, 60), cv::Point(600, 400), cv::Point(250, 300)}) {
    const Vec3 d = T_w_c.rotation() * Vec3((px.x - cam.cx) / cam.fx, (px.y - cam.cy) / cam.fy, 1.0);
    const auto hit = scene.raycast({T_w_c.translation(), d});
    ASSERT_TRUE(hit);
    EXPECT_NEAR(depth.at<float>(px), hit->t, 1e-4);
    const Face& f = scene.faces[static_cast<size_t>(hit->face)];
    const Vec3 p = T_w_c.translation() + hit->t * d;
    const double e = scene.direct_illuminance(p, f.normal()) + scene.indirect_illuminance();
    // Bounds of the reflectance over the texels around the point (the lookup is filtered).
    const Texture& tex = scene.textures[static_cast<size_t>(f.texture)];
    const double rho = tex.sample(p[f.u_axis()] - f.u_lo, p[f.v_axis()] - f.v_lo, 0.0);
    if (rho <= 0) continue;
    EXPECT_NEAR(luminance.at<float>(px), rho * e / M_PI, 0.15 * rho * e / M_PI) << px;
    ++checked;
  }
  EXPECT_GE(checked, 3);
}

// The textures give ORB plenty of corners that are found again in the next frame.
TEST(Renderer, OrbFindsRepeatableCornersInConsecutiveFrames) {
  Scene scene = make_room_scene();
  scene.set_work_plane_illuminance(20.0);
  const io::CameraParams cam = render_camera(20.0);
  const Renderer renderer(scene, cam);
  std::vector<double> t = {0.0, 0.05, 5.0, 5.05};
  const auto poses = rectangle_trajectory(RectanglePath{}, t, 20.0, 2, 1);
  auto image = [&](const SE3& T_w_c) {
    cv::Mat luminance, img;
    renderer.render(T_w_c, luminance);
    luminance.convertTo(img, CV_8U, 255.0 / 2.0);  // ~2 cd/m^2 to white
    return img;
  };
  auto orb = cv::ORB::create(1000);
  for (size_t k = 0; k < poses.size(); k += 2) {
    std::vector<cv::KeyPoint> kp0, kp1;
    cv::Mat d0, d1;
    orb->detectAndCompute(image(poses[k]), cv::noArray(), kp0, d0);
    orb->detectAndCompute(image(poses[k + 1]), cv::noArray(), kp1, d1);
    EXPECT_GE(kp0.size(), 900u);
    std::vector<cv::DMatch> matches;
    cv::BFMatcher(cv::NORM_HAMMING, true).match(d0, d1, matches);
    std::vector<cv::Point2f> a, b;
    for (const auto& m : matches) {
      if (m.distance > 50) continue;
      a.push_back(kp0[m.queryIdx].pt);
      b.push_back(kp1[m.trainIdx].pt);
    }
    ASSERT_GE(a.size(), 8u);
    std::vector<uchar> inliers;
    cv::findFundamentalMat(a, b, cv::FM_RANSAC, 1.0, 0.999, inliers);
    EXPECT_GE(std::count(inliers.begin(), inliers.end(), 1), 300) << "frame pair " << k;
  }
}
