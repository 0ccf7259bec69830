#include <gtest/gtest.h>

#include <random>

#include "optimize/bundle_adjuster.h"

using namespace darkslam;
using namespace darkslam::optimize;

namespace {
const PinholeIntrinsics kK{520, 520, 320, 240};
}

namespace {
struct Window {
  std::vector<SE3> truth;
  std::vector<BAPoint> points, points_true;
  std::vector<BAKeyframe> kfs;
  std::vector<BAObservation> obs;
  std::vector<bool> gross;
};

Window make_window() {
  Window w;
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> noise(0, 0.5), jitter(0, 0.2);
  // Six keyframes along a line, looking down +z; the first two fixed (gauge and scale).
  for (int i = 0; i < 6; ++i) {
    w.truth.push_back(SE3(Eigen::AngleAxisd(0.02 * i, Vec3::UnitY()).toRotationMatrix(), Vec3(-0.3 * i, 0.02 * i, 0)));
  }
  for (int j = 0; j < 300; ++j) {
    const Vec3 p(3 * u(rng), 2 * u(rng), 6 + 2 * u(rng));
    w.points_true.push_back({p});
    w.points.push_back({p + Vec3(jitter(rng), jitter(rng), jitter(rng))});
  }
  for (int i = 0; i < 6; ++i) {
    SE3 T = w.truth[static_cast<size_t>(i)];
    if (i >= 2) T = SE3(Eigen::AngleAxisd(0.01, Vec3(u(rng), u(rng), u(rng)).normalized()).toRotationMatrix(),
                        Vec3(0.03 * u(rng), 0.03 * u(rng), 0.03 * u(rng))) * T;
    w.kfs.push_back({T, i < 2});
  }
  for (size_t i = 0; i < w.kfs.size(); ++i) {
    for (size_t j = 0; j < w.points.size(); ++j) {
      const Vec3 p_c = w.truth[i] * w.points_true[j].p_w;
      Vec2 px(kK.fx * p_c.x() / p_c.z() + kK.cx, kK.fy * p_c.y() / p_c.z() + kK.cy);
      const bool out = (i * 300 + j) % 37 == 0;
      px += out ? Vec2(25 + 10 * u(rng), -25) : Vec2(noise(rng), noise(rng));
      w.obs.push_back({i, j, px, 1.0});
      w.gross.push_back(out);
    }
  }
  return w;
}

void local_window(BaSolver solver) {
  Window w = make_window();
  auto mean_point_error = [&] {
    double err = 0;
    for (size_t j = 0; j < w.points.size(); ++j) err += (w.points[j].p_w - w.points_true[j].p_w).norm();
    return err / static_cast<double>(w.points.size());
  };
  const double initial_point_error = mean_point_error();
  BAOptions o;
  o.solver = solver;
  const BAResult r = bundle_adjust(w.kfs, w.points, w.obs, kK, o);
  EXPECT_FALSE(r.aborted);
  EXPECT_LT(r.final_rms_px, r.initial_rms_px);
  EXPECT_LT(r.final_rms_px, 0.9);  // whitened with sigma 1: about sqrt(2) * 0.5 for 0.5 px noise
  for (size_t i = 2; i < w.kfs.size(); ++i) {
    EXPECT_LT((w.kfs[i].T_c_w.inverse().translation() - w.truth[i].inverse().translation()).norm(), 0.01) << i;
  }
  EXPECT_EQ(w.kfs[0].T_c_w.translation(), w.truth[0].translation());  // fixed stays fixed
  int missed = 0;
  for (size_t i = 0; i < w.obs.size(); ++i) missed += w.gross[i] && !r.outlier[i];
  EXPECT_EQ(missed, 0);
  EXPECT_LT(mean_point_error(), initial_point_error / 3);
  EXPECT_LT(mean_point_error(), 0.06);
}

}  // namespace

TEST(BundleAdjuster, LocalWindowConvergesWithOutliers) { local_window(BaSolver::Ceres); }
TEST(BundleAdjuster, SchurSolverLocalWindowConvergesWithOutliers) { local_window(BaSolver::Schur); }

// The Schur-complement solver solves Ceres' problem with the same residual, loss, trust region,
// iteration limits and stopping rules: the same outliers and cost, and poses and points far
// closer to Ceres' than to the truth (0.01 m).
TEST(BundleAdjuster, SchurSolverMatchesCeres) {
  Window a = make_window(), b = make_window();
  BAOptions oa, ob;
  oa.solver = BaSolver::Ceres;
  ob.solver = BaSolver::Schur;
  const BAResult ra = bundle_adjust(a.kfs, a.points, a.obs, kK, oa);
  const BAResult rb = bundle_adjust(b.kfs, b.points, b.obs, kK, ob);
  EXPECT_EQ(ra.outlier, rb.outlier);
  EXPECT_NEAR(ra.final_rms_px, rb.final_rms_px, 1e-6);
  for (size_t i = 0; i < a.kfs.size(); ++i) {
    EXPECT_LT((a.kfs[i].T_c_w.translation() - b.kfs[i].T_c_w.translation()).norm(), 2e-4) << i;
    EXPECT_LT(a.kfs[i].T_c_w.quat().angularDistance(b.kfs[i].T_c_w.quat()), 5e-5) << i;
  }
  double worst = 0;
  for (size_t j = 0; j < a.points.size(); ++j) worst = std::max(worst, (a.points[j].p_w - b.points[j].p_w).norm());
  EXPECT_LT(worst, 2e-3);
}

// A problem too large to keep its pose-point blocks (a global BA) computes them again in each
// solve: the same operations on the same values, so the same result to the last bit.
TEST(BundleAdjuster, SchurSolverWithoutStoredBlocksGivesTheSameResult) {
  Window a = make_window(), b = make_window();
  BAOptions oa, ob;
  oa.solver = ob.solver = BaSolver::Schur;
  ASSERT_LT(a.obs.size() * 144, oa.schur_max_stored_block_bytes);  // kept
  ob.schur_max_stored_block_bytes = 0;                               // computed again
  const BAResult ra = bundle_adjust(a.kfs, a.points, a.obs, kK, oa);
  const BAResult rb = bundle_adjust(b.kfs, b.points, b.obs, kK, ob);
  EXPECT_EQ(ra.outlier, rb.outlier);
  EXPECT_EQ(ra.final_rms_px, rb.final_rms_px);
  EXPECT_LT(ra.final_rms_px, ra.initial_rms_px);
  for (size_t i = 0; i < a.kfs.size(); ++i) {
    EXPECT_EQ(a.kfs[i].T_c_w.translation(), b.kfs[i].T_c_w.translation()) << i;
    EXPECT_EQ(a.kfs[i].T_c_w.quat().coeffs(), b.kfs[i].T_c_w.quat().coeffs()) << i;
  }
  for (size_t j = 0; j < a.points.size(); ++j) EXPECT_EQ(a.points[j].p_w, b.points[j].p_w) << j;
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
  for (const BaSolver solver : {BaSolver::Ceres, BaSolver::Schur}) {
    BAOptions o;
    o.abort = &abort;
    o.solver = solver;
    std::vector<BAKeyframe> k2 = kfs;
    std::vector<BAPoint> p2 = pts;
    EXPECT_TRUE(bundle_adjust(k2, p2, obs, kK, o).aborted);
  }
}
