// The Sim(3) solver on synthetic correspondences: two cameras see the same points, camera 2's
// map at another scale (monocular scale drift), with a share of wrong matches.
#include <gtest/gtest.h>

#include <random>

#include "geometry/sim3_solver.h"

using namespace darkslam;
using namespace darkslam::geometry;

namespace {

Mat33 test_K() {
  Mat33 K;
  K << 520, 0, 320, 0, 520, 240, 0, 0, 1;
  return K;
}

Vec2 project(const Mat33& K, const Vec3& p) { return {K(0, 0) * p.x() / p.z() + K(0, 2), K(1, 1) * p.y() / p.z() + K(1, 2)}; }

struct Synthetic {
  std::vector<Sim3Correspondence> corr;
  std::vector<bool> outlier;
  Sim3 S_1_2;
};

// n points in front of camera 1; camera 2's coordinates are S_2_1 * p1, so p1 = S_1_2 * p2.
Synthetic make(int n, double outlier_ratio, double pixel_noise, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> noise(0, pixel_noise);
  Synthetic s;
  s.S_1_2 = Sim3(Quat(Eigen::AngleAxisd(0.3, Vec3(0.2, 1, 0.1).normalized())), Vec3(0.4, -0.1, 0.2), 1.7);
  const Sim3 S_2_1 = s.S_1_2.inverse();
  const Mat33 K = test_K();
  for (int i = 0; i < n; ++i) {
    const Vec3 p1(2 * u(rng), 1.5 * u(rng), 4 + u(rng));
    Vec3 p2 = S_2_1 * p1;
    const bool bad = u(rng) * 0.5 + 0.5 < outlier_ratio;
    if (bad) p2 = S_2_1 * Vec3(2 * u(rng), 1.5 * u(rng), 4 + u(rng));  // a wrong match: another point
    Sim3Correspondence c;
    c.p1_c = p1;
    c.p2_c = p2;
    c.px1 = project(K, p1) + Vec2(noise(rng), noise(rng));
    c.px2 = project(K, bad ? S_2_1 * p1 : p2) + Vec2(noise(rng), noise(rng));
    // The 3D points carry triangulation noise too.
    c.p1_c += 0.002 * Vec3(u(rng), u(rng), u(rng));
    s.corr.push_back(c);
    s.outlier.push_back(bad);
  }
  return s;
}

double rotation_error_deg(const Mat33& a, const Mat33& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * 180.0 / M_PI;
}

}  // namespace

TEST(Sim3Solver, ClosedFormRecoversExactSimilarity) {
  const Synthetic s = make(10, 0.0, 0.0, 3);
  std::vector<Vec3> p1, p2;
  for (const auto& c : s.corr) p1.push_back(s.S_1_2 * c.p2_c), p2.push_back(c.p2_c);
  Sim3 S;
  ASSERT_TRUE(align_sim3(p1, p2, S));
  EXPECT_NEAR(S.scale(), 1.7, 1e-9);
  EXPECT_LT(rotation_error_deg(S.rotation(), s.S_1_2.rotation()), 1e-6);
  EXPECT_LT((S.translation() - s.S_1_2.translation()).norm(), 1e-9);
}

TEST(Sim3Solver, ClosedFormRejectsCollinearPoints) {
  std::vector<Vec3> p;
  for (int i = 0; i < 5; ++i) p.push_back(Vec3(i, 2 * i, 3 * i + 1));
  Sim3 S;
  EXPECT_FALSE(align_sim3(p, p, S));
  EXPECT_FALSE(align_sim3({Vec3(0, 0, 1), Vec3(1, 0, 1)}, {Vec3(0, 0, 1), Vec3(1, 0, 1)}, S));
}

TEST(Sim3Solver, RansacRecoversScaleRotationTranslationWithOutliers) {
  const Synthetic s = make(200, 0.4, 0.5, 11);
  const auto r = ransac_sim3(s.corr, test_K(), {});
  ASSERT_TRUE(r.ok);
  EXPECT_NEAR(r.S_1_2.scale(), 1.7, 0.02);
  EXPECT_LT(rotation_error_deg(r.S_1_2.rotation(), s.S_1_2.rotation()), 0.5);
  EXPECT_LT((r.S_1_2.translation() - s.S_1_2.translation()).norm(), 0.03);
  // Inliers are the true matches (a wrong match may by chance reproject close enough).
  int true_in = 0, false_in = 0, n_true = 0;
  for (size_t i = 0; i < s.corr.size(); ++i) {
    n_true += !s.outlier[i];
    if (r.inlier[i]) (s.outlier[i] ? false_in : true_in)++;
  }
  EXPECT_GT(true_in, 0.95 * n_true);
  EXPECT_LT(false_in, 3);
  EXPECT_EQ(r.n_inliers, true_in + false_in);
}

TEST(Sim3Solver, RansacIsDeterministicForASeed) {
  const Synthetic s = make(120, 0.5, 0.5, 5);
  Sim3RansacOptions o;
  o.seed = 42;
  const auto a = ransac_sim3(s.corr, test_K(), o);
  const auto b = ransac_sim3(s.corr, test_K(), o);
  ASSERT_TRUE(a.ok);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ(a.inlier, b.inlier);
  EXPECT_EQ(a.S_1_2.scale(), b.S_1_2.scale());
}

TEST(Sim3Solver, RansacFailsWithoutEnoughConsistentMatches) {
  Synthetic s = make(60, 1.0, 0.5, 9);  // every match wrong
  const auto r = ransac_sim3(s.corr, test_K(), {});
  EXPECT_FALSE(r.ok);
  EXPECT_LT(r.n_inliers, 20);
}
