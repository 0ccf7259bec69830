#include <gtest/gtest.h>

#include "eval/association.h"

using namespace darkslam;
using namespace darkslam::eval;

namespace {

constexpr int64_t kMs = 1'000'000;

io::Trajectory at_times(const std::vector<int64_t>& t_ms, double x_per_s = 1.0) {
  io::Trajectory t;
  for (int64_t ms : t_ms) t.push_back({ms * kMs, SE3(Quat::Identity(), Vec3(x_per_s * 1e-3 * static_cast<double>(ms), 0, 0))});
  return t;
}

}  // namespace

TEST(Association, NearestWithinMaxDiff) {
  const auto gt = at_times({0, 10, 20, 30, 40});
  const auto est = at_times({4, 16, 55});
  AssocOptions o;
  o.max_diff_s = 0.005;
  const Association a = associate(est, gt, o);
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a.est_index, (std::vector<size_t>{0, 1}));
  EXPECT_DOUBLE_EQ(a.T_w_c_gt[0].translation().x(), 0.0);
  EXPECT_DOUBLE_EQ(a.T_w_c_gt[1].translation().x(), 0.020);
}

TEST(Association, TiesGoToTheEarlierSample) {
  const auto gt = at_times({0, 10});
  const Association a = associate(at_times({5}), gt, {});
  ASSERT_EQ(a.size(), 1u);
  EXPECT_DOUBLE_EQ(a.T_w_c_gt[0].translation().x(), 0.0);
}

TEST(Association, EvoWalksTheShorterTrajectory) {
  // The estimate is longer here: evo pairs every ground-truth stamp with its nearest estimate,
  // so one estimate can serve two ground-truth samples; "nearest" walks the estimates.
  const auto gt = at_times({0, 100});
  const auto est = at_times({0, 4, 8, 12, 96});
  AssocOptions o;
  o.max_diff_s = 0.01;
  o.mode = AssocMode::Evo;
  const Association evo = associate(est, gt, o);
  ASSERT_EQ(evo.size(), 2u);
  EXPECT_EQ(evo.est_index, (std::vector<size_t>{0, 4}));
  EXPECT_EQ(evo.t_ns, (std::vector<int64_t>{0, 100 * kMs}));
  o.mode = AssocMode::Nearest;
  EXPECT_EQ(associate(est, gt, o).size(), 4u);  // 0, 4, 8 -> 0; 96 -> 100
}

TEST(Association, InterpolatesPositionAndSlerpsRotation) {
  io::Trajectory gt;
  gt.push_back({0, SE3(Quat::Identity(), Vec3(0, 0, 0))});
  gt.push_back({100 * kMs, SE3(Quat(Eigen::AngleAxisd(0.8, Vec3::UnitZ())), Vec3(1, 2, 0))});
  io::Trajectory est = at_times({25});
  AssocOptions o;
  o.mode = AssocMode::Interp;
  const Association a = associate(est, gt, o);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_LT((a.T_w_c_gt[0].translation() - Vec3(0.25, 0.5, 0)).norm(), 1e-12);
  const Eigen::AngleAxisd aa(a.T_w_c_gt[0].quat());
  EXPECT_NEAR(aa.angle(), 0.2, 1e-12);
}

TEST(Association, InterpolationNeedsBothNeighboursWithinTheBracket) {
  const auto gt = at_times({0, 600, 700, 1000});
  AssocOptions o;
  o.mode = AssocMode::Interp;
  o.max_gap_s = 0.5;
  // 50 ms: the next sample is 550 ms away. 650: both 50 ms away. 1200: outside. 850: 150 ms each.
  const Association a = associate(at_times({50, 650, 850, 1200}), gt, o);
  EXPECT_EQ(a.est_index, (std::vector<size_t>{1, 2}));
  // The bracket is strict, as OpenLORIS' "max(...) < max_difference".
  o.max_gap_s = 0.3;
  EXPECT_EQ(associate(at_times({700}), at_times({400, 700}), o).size(), 0u);
  EXPECT_EQ(associate(at_times({700}), at_times({401, 700}), o).size(), 1u);
}

TEST(Association, InterpolationAcceptsARepeatedGroundTruthStamp) {
  const auto gt = at_times({0, 0, 10});
  AssocOptions o;
  o.mode = AssocMode::Interp;
  const Association a = associate(at_times({0, 5}), gt, o);
  ASSERT_EQ(a.size(), 2u);
  EXPECT_TRUE(a.T_w_c_gt[0].translation().allFinite());
  EXPECT_DOUBLE_EQ(a.T_w_c_gt[0].translation().x(), 0.0);
}
