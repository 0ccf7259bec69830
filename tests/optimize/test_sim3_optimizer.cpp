// Sim(3) refinement of a loop's similarity from a perturbed start, with wrong matches.
#include <gtest/gtest.h>

#include <random>

#include "optimize/sim3_optimizer.h"

using namespace darkslam;
using namespace darkslam::optimize;

TEST(Sim3Optimizer, RefinesPerturbedSimilarityAndFlagsOutliers) {
  const PinholeIntrinsics K{520, 520, 320, 240};
  const Sim3 truth(Quat(Eigen::AngleAxisd(0.4, Vec3(0, 1, 0.2).normalized())), Vec3(0.3, 0.1, -0.2), 0.6);
  const Sim3 S_2_1 = truth.inverse();
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> noise(0, 0.7);
  auto project = [&](const Vec3& p) { return Vec2(K.fx * p.x() / p.z() + K.cx, K.fy * p.y() / p.z() + K.cy); };
  std::vector<Sim3Match> matches;
  std::vector<bool> wrong;
  for (int i = 0; i < 150; ++i) {
    Sim3Match m;
    m.p1_c = Vec3(2 * u(rng), 1.5 * u(rng), 4 + u(rng));
    m.p2_c = S_2_1 * m.p1_c;
    const bool bad = i % 5 == 0;
    m.px1 = project(m.p1_c) + Vec2(noise(rng), noise(rng));
    m.px2 = project(m.p2_c) + Vec2(noise(rng), noise(rng));
    if (bad) m.px2 += Vec2(40 + 20 * u(rng), 30 * u(rng));
    matches.push_back(m);
    wrong.push_back(bad);
  }
  Sim3 S(Quat(Eigen::AngleAxisd(0.03, Vec3(1, 0, 0))) * truth.quat(), truth.translation() + Vec3(0.05, -0.04, 0.03),
         truth.scale() * 1.1);
  const auto r = optimize_sim3(S, matches, K);
  EXPECT_NEAR(S.scale(), truth.scale(), 0.01);
  EXPECT_LT(Eigen::AngleAxisd(S.rotation().transpose() * truth.rotation()).angle() * 180 / M_PI, 0.3);
  EXPECT_LT((S.translation() - truth.translation()).norm(), 0.02);
  int flagged_wrong = 0, flagged_right = 0;
  for (size_t i = 0; i < matches.size(); ++i) (wrong[i] ? flagged_wrong : flagged_right) += r.outlier[i];
  EXPECT_EQ(flagged_wrong, 30);
  EXPECT_LT(flagged_right, 8);
  EXPECT_EQ(r.n_inliers, 150 - flagged_wrong - flagged_right);
}
