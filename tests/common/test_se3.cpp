#include <gtest/gtest.h>

#include <random>

#include "common/types.h"

using namespace darkslam;

namespace {
SE3 random_pose(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  Quat q(n(rng), n(rng), n(rng), n(rng));
  return SE3(q.normalized(), Vec3(n(rng), n(rng), n(rng)));
}
}  // namespace

TEST(SE3, InverseAndComposition) {
  std::mt19937 rng(1);
  for (int i = 0; i < 50; ++i) {
    const SE3 T_a_b = random_pose(rng), T_b_c = random_pose(rng);
    const Vec3 p_c(0.3, -1.2, 2.0);
    EXPECT_LT(((T_a_b * T_b_c) * p_c - T_a_b * (T_b_c * p_c)).norm(), 1e-12);
    EXPECT_LT(((T_a_b.inverse() * T_a_b) * p_c - p_c).norm(), 1e-12);
    EXPECT_LT((T_a_b.matrix() * T_a_b.inverse().matrix() - Mat44::Identity()).norm(), 1e-12);
  }
}

TEST(SE3, FromMatrixProjectsNoisyRotation) {
  std::mt19937 rng(2);
  const SE3 T = random_pose(rng);
  Mat34 m = T.matrix3x4();
  m(0, 1) += 1e-4;  // a slightly non-orthonormal block, as in text files with few digits
  const SE3 back = SE3::from_matrix(m);
  EXPECT_LT((back.rotation() * back.rotation().transpose() - Mat33::Identity()).norm(), 1e-12);
  EXPECT_LT((back.rotation() - T.rotation()).norm(), 1e-3);
  EXPECT_EQ(back.translation(), T.translation());
}
