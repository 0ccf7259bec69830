#include <gtest/gtest.h>

#include <random>

#include "optimize/bundle_adjuster.h"

using namespace darkslam;
using namespace darkslam::optimize;

namespace {
const PinholeIntrinsics kK{520, 520, 320, 240};
}

TEST(BundleAdjuster, LocalWindowConvergesWithOutliers) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> noise(0, 0.5), jitter(0, 0.2);
  // Six keyframes along a line, looking down +z; the first two fixed (gauge and scale).
  std::vector<SE3> truth;
  for (int i = 0; i < 6; ++i) {
    truth.push_back(SE3(Eigen::AngleAxisd(0.02 * i, Vec3::UnitY()).toRotationMatrix(), Vec3(-0.3 * i, 0.02 * i, 0)));
  }
  std::vector<BAPoint> points, points_true;
  for (int j = 0; j < 300; ++j) {
    const Vec3 p(3 * u(rng), 2 * u(rng), 6 + 2 * u(rng));
    points_true.push_back({p});
    points.push_back({p + Vec3(jitter(rng), jitter(rng), jitter(rng))});
  }
  std::vector<BAKeyframe> kfs;
  for (int i = 0; i < 6; ++i) {
    SE3 T = truth[static_cast<size_t>(i)];
    if (i >= 2) T = SE3(Eigen::AngleAxisd(0.01, Vec3(u(rng), u(rng), u(rng)).normalized()).toRotationMatrix(),
                        Vec3(0.03 * u(rng), 0.03 * u(rng), 0.03 * u(rng))) * T;
    kfs.push_back({T, i < 2});
  }
  std::vector<BAObservation> obs;
  std::vector<bool> gross;
  for (size_t i = 0; i < kfs.size(); ++i) {
    for (size_t j = 0; j < points.size(); ++j) {
      const Vec3 p_c = truth[i] * points_true[j].p_w;
      Vec2 px(kK.fx * p_c.x() / p_c.z() + kK.cx, kK.fy * p_c.y() / p_c.z() + kK.cy);
      const bool out = (i * 300 + j) % 37 == 0;
      px += out ? Vec2(25 + 10 * u(rng), -25) : Vec2(noise(rng), noise(rng));
      obs.push_back({i, j, px, 1.0});
      gross.push_back(out);
    }
  }
  auto mean_point_error = [&] {
    double err = 0;
    for (size_t j = 0; j < points.size(); ++j) err += (points[j].p_w - points_true[j].p_w).norm();
    return err / static_cast<double>(points.size());
  };
  const double initial_point_error = mean_point_error();
  const BAResult r = bundle_adjust(kfs, points, obs, kK);
  EXPECT_FALSE(r.aborted);
  EXPECT_LT(r.final_rms_px, r.initial_rms_px);
  EXPECT_LT(r.final_rms_px, 0.9);  // whitened with sigma 1: about sqrt(2) * 0.5 for 0.5 px noise
  for (size_t i = 2; i < kfs.size(); ++i) {
    EXPECT_LT((kfs[i].T_c_w.inverse().translation() - truth[i].inverse().translation()).norm(), 0.01) << i;
  }
  EXPECT_EQ(kfs[0].T_c_w.translation(), truth[0].translation());  // fixed stays fixed
  int missed = 0;
  for (size_t i = 0; i < obs.size(); ++i) missed += gross[i] && !r.outlier[i];
  EXPECT_EQ(missed, 0);
  EXPECT_LT(mean_point_error(), initial_point_error / 3);
  EXPECT_LT(mean_point_error(), 0.06);
}

TEST(BundleAdjuster, AbortFlagStopsEarly) {
  std::vector<BAKeyframe> kfs = {{SE3(), true}, {SE3(Quat::Identity(), Vec3(-0.2, 0, 0)), false}};
  std::vector<BAPoint> pts = {{Vec3(0, 0, 5)}, {Vec3(1, 0, 5)}, {Vec3(0, 1, 5)}, {Vec3(1, 1, 6)}};
  std::vector<BAObservation> obs;
  for (size_t i = 0; i < 2; ++i)
    for (size_t j = 0; j < pts.size(); ++j) {
      const Vec3 p = kfs[i].T_c_w * pts[j].p_w;
      obs.push_back({i, j, Vec2(kK.fx * p.x() / p.z() + kK.cx + 3, kK.fy * p.y() / p.z() + kK.cy), 1.0});
    }
  std::atomic<bool> abort{true};
  BAOptions o;
  o.abort = &abort;
  EXPECT_TRUE(bundle_adjust(kfs, pts, obs, kK, o).aborted);
}
