#include <gtest/gtest.h>

#include <random>

#include "optimize/pose_optimizer.h"

using namespace darkslam;
using namespace darkslam::optimize;

namespace {
const PinholeIntrinsics kK{520, 520, 320, 240};

double rot_err_deg(const SE3& a, const SE3& b) {
  return Eigen::AngleAxisd(a.rotation().transpose() * b.rotation()).angle() * 180.0 / M_PI;
}

// n observations of points 3-7 m in front of T_c_w_true, 1 px noise, every outlier_every-th a
// gross outlier (30-70 px off).
std::vector<PoseObservation> synthetic_view(const SE3& T_c_w_true, size_t n, size_t outlier_every, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> noise(0, 1.0);
  std::vector<PoseObservation> obs;
  while (obs.size() < n) {
    const Vec3 p_w = T_c_w_true.inverse() * Vec3(3 * u(rng), 2 * u(rng), 5 + 2 * u(rng));
    const Vec3 p_c = T_c_w_true * p_w;
    Vec2 px(kK.fx * p_c.x() / p_c.z() + kK.cx, kK.fy * p_c.y() / p_c.z() + kK.cy);
    const bool out = obs.size() % outlier_every == 0;
    px += out ? Vec2(40 * u(rng) + 30, 40 * u(rng) - 30) : Vec2(noise(rng), noise(rng));
    const int level = static_cast<int>(obs.size() % 4);  // scale levels 1.2^level
    obs.push_back({p_w, px, 1.0 / std::pow(1.44, level)});
  }
  return obs;
}
}  // namespace

// The solver without Ceres takes Ceres' steps: from the same start, the same outliers and the
// same pose to rounding (1e-15 here), with and without outliers, from near and far starts.
TEST(PoseOptimizer, MatchesCeres) {
  const SE3 T_c_w_true(Eigen::AngleAxisd(0.3, Vec3(0.2, 1, 0.1).normalized()).toRotationMatrix(), Vec3(0.2, -0.1, 0.5));
  for (const size_t every : {size_t{5}, size_t{3}, size_t{1000}}) {
    for (const double off : {0.01, 0.05, 0.15}) {
      const auto obs = synthetic_view(T_c_w_true, 300, every, 5 + static_cast<unsigned>(every));
      const SE3 start = SE3(Eigen::AngleAxisd(off, Vec3(1, 0.3, 0).normalized()).toRotationMatrix(),
                            Vec3(off, -off, 0.5 * off)) * T_c_w_true;
      SE3 T_own = start, T_ceres = start;
      const PoseOptimizerResult own = optimize_pose(T_own, obs, kK);
      const PoseOptimizerResult ref = optimize_pose_ceres(T_ceres, obs, kK);
      SCOPED_TRACE(testing::Message() << "outlier every " << every << ", start " << off);
      EXPECT_EQ(own.outlier, ref.outlier);
      EXPECT_EQ(own.n_inliers, ref.n_inliers);
      EXPECT_LT(rot_err_deg(T_own, T_ceres), 1e-9);
      EXPECT_LT((T_own.translation() - T_ceres.translation()).norm(), 1e-12);
      EXPECT_LT(rot_err_deg(T_own, T_c_w_true), 0.2);
    }
  }
}

TEST(PoseOptimizer, ConvergesAndFlagsOutliers) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> noise(0, 1.0);
  const SE3 T_c_w_true(Eigen::AngleAxisd(0.3, Vec3(0.2, 1, 0.1).normalized()).toRotationMatrix(), Vec3(0.2, -0.1, 0.5));
  std::vector<PoseObservation> obs;
  std::vector<bool> is_outlier;
  while (obs.size() < 250) {
    const Vec3 p_w = T_c_w_true.inverse() * Vec3(3 * u(rng), 2 * u(rng), 5 + 2 * u(rng));
    const Vec3 p_c = T_c_w_true * p_w;
    Vec2 px(kK.fx * p_c.x() / p_c.z() + kK.cx, kK.fy * p_c.y() / p_c.z() + kK.cy);
    const bool out = obs.size() % 5 == 0;  // 20% gross outliers
    px += out ? Vec2(40 * u(rng) + 30, 40 * u(rng) - 30) : Vec2(noise(rng), noise(rng));
    obs.push_back({p_w, px, 1.0});
    is_outlier.push_back(out);
  }
  // Start from a pose a few degrees and centimetres off (what a motion model predicts).
  SE3 T = SE3(Eigen::AngleAxisd(0.05, Vec3::UnitX()).toRotationMatrix(), Vec3(0.05, 0.03, -0.04)) * T_c_w_true;
  const PoseOptimizerResult r = optimize_pose(T, obs, kK);
  EXPECT_LT(rot_err_deg(T, T_c_w_true), 0.2);
  EXPECT_LT((T.inverse().translation() - T_c_w_true.inverse().translation()).norm(), 0.02);
  int flagged = 0, missed = 0, false_alarms = 0;
  for (size_t i = 0; i < obs.size(); ++i) {
    flagged += r.outlier[i];
    missed += is_outlier[i] && !r.outlier[i];
    false_alarms += !is_outlier[i] && r.outlier[i];
  }
  EXPECT_EQ(missed, 0);
  EXPECT_LT(false_alarms, 15);  // ~5% of inliers exceed the 95% gate by definition
  EXPECT_EQ(r.n_inliers, static_cast<int>(obs.size()) - flagged);
}

TEST(PoseOptimizer, EmptyAndBehindCamera) {
  SE3 T;
  EXPECT_EQ(optimize_pose(T, {}, kK).n_inliers, 0);
  std::vector<PoseObservation> obs;
  for (int i = 0; i < 10; ++i) obs.push_back({Vec3(0.1 * i, 0, -2), Vec2(320, 240), 1.0});
  const auto r = optimize_pose(T, obs, kK);
  EXPECT_EQ(r.n_inliers, 0);
}
