#include <gtest/gtest.h>

#include <random>

#include "common/error.h"
#include "eval/alignment.h"

using namespace darkslam;
using namespace darkslam::eval;

namespace {

Mat33 random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> g(0, 1);
  return Quat(g(rng), g(rng), g(rng), g(rng)).normalized().toRotationMatrix();
}

struct Problem {
  std::vector<Vec3> p_est, p_gt;
  std::vector<Mat33> R_est, R_gt;
  Sim3 truth;  // S_gt_est
};

// Random camera poses in the estimate frame, mapped into the ground-truth world by `truth`.
Problem make_problem(size_t n, double spread_m, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  Problem p;
  p.truth.R = random_rotation(rng);
  p.truth.t = Vec3(g(rng), g(rng), g(rng));
  p.truth.s = 2.7;
  for (size_t i = 0; i < n; ++i) {
    const Vec3 x(spread_m * g(rng), spread_m * g(rng), spread_m * g(rng));
    const Mat33 R = random_rotation(rng);
    p.p_est.push_back(x);
    p.R_est.push_back(R);
    p.p_gt.push_back(p.truth * x);
    p.R_gt.push_back(p.truth.R * R);
  }
  return p;
}

void expect_near(const Sim3& a, const Sim3& b, double tol) {
  EXPECT_LT((a.R - b.R).norm(), tol);
  EXPECT_LT((a.t - b.t).norm(), tol);
  EXPECT_NEAR(a.s, b.s, tol);
}

}  // namespace

TEST(Alignment, Sim3RecoversTheTransformFromPositions) {
  const Problem p = make_problem(50, 1.0, 1);
  const Sim3 S = fit_alignment(p.p_est, p.p_gt, {}, {}, {});
  expect_near(S, p.truth, 1e-9);
}

TEST(Alignment, Sim3RecoversTheTransformFromOrientations) {
  const Problem p = make_problem(50, 1.0, 2);
  AlignOptions o;
  o.rotation = RotationSource::Orientations;
  expect_near(fit_alignment(p.p_est, p.p_gt, p.R_est, p.R_gt, o), p.truth, 1e-9);
}

TEST(Alignment, Se3KeepsUnitScale) {
  Problem p = make_problem(30, 1.0, 3);
  AlignOptions o;
  o.mode = AlignMode::Se3;
  // Same rigid motion without scale.
  for (size_t i = 0; i < p.p_est.size(); ++i) p.p_gt[i] = p.truth.R * p.p_est[i] + p.truth.t;
  const Sim3 S = fit_alignment(p.p_est, p.p_gt, {}, {}, o);
  EXPECT_DOUBLE_EQ(S.s, 1.0);
  EXPECT_LT((S.R - p.truth.R).norm(), 1e-9);
  EXPECT_LT((S.t - p.truth.t).norm(), 1e-9);
}

TEST(Alignment, ScaleModeAppliesOnlyTheScale) {
  const Problem p = make_problem(30, 1.0, 4);
  AlignOptions o;
  o.mode = AlignMode::Scale;
  const Sim3 S = fit_alignment(p.p_est, p.p_gt, {}, {}, o);
  EXPECT_NEAR(S.s, p.truth.s, 1e-9);
  EXPECT_EQ(S.R, Mat33::Identity());
  EXPECT_EQ(S.t, Vec3::Zero());
}

TEST(Alignment, NoneIsTheIdentity) {
  const Problem p = make_problem(5, 1.0, 5);
  AlignOptions o;
  o.mode = AlignMode::None;
  const Sim3 S = fit_alignment(p.p_est, p.p_gt, {}, {}, o);
  EXPECT_EQ(S.R, Mat33::Identity());
  EXPECT_EQ(S.s, 1.0);
}

TEST(Alignment, FirstNUsesOnlyTheFirstPairs) {
  Problem p = make_problem(40, 1.0, 6);
  for (size_t i = 10; i < p.p_gt.size(); ++i) p.p_gt[i] += Vec3(5, -3, 2);  // a later drift
  AlignOptions o;
  o.first_n = 10;
  expect_near(fit_alignment(p.p_est, p.p_gt, {}, {}, o), p.truth, 1e-9);
  o.first_n = 0;
  EXPECT_GT((fit_alignment(p.p_est, p.p_gt, {}, {}, o).t - p.truth.t).norm(), 0.1);
}

// On a rotation-dominant sequence positions hardly move: with a little noise the rotation of a
// position-only fit is far off, while the orientations pin it down.
TEST(Alignment, OrientationsFixRotationWhenPositionsBarelyMove) {
  Problem p = make_problem(30, 0.01, 7);
  std::mt19937 rng(8);
  std::normal_distribution<double> noise(0, 0.005);
  for (auto& x : p.p_gt) x += Vec3(noise(rng), noise(rng), noise(rng));
  AlignOptions o;
  const double angle_positions = rotation_angle_deg(fit_alignment(p.p_est, p.p_gt, p.R_est, p.R_gt, o).R.transpose() * p.truth.R);
  o.rotation = RotationSource::Orientations;
  const double angle_orientations =
      rotation_angle_deg(fit_alignment(p.p_est, p.p_gt, p.R_est, p.R_gt, o).R.transpose() * p.truth.R);
  EXPECT_GT(angle_positions, 1.0);
  EXPECT_LT(angle_orientations, 1e-6);
}

TEST(Alignment, TooFewPairsIsAnError) {
  const Problem p = make_problem(2, 1.0, 9);
  try {
    fit_alignment(p.p_est, p.p_gt, {}, {}, {});
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("at least 3 matched poses, got 2"), std::string::npos) << e.what();
  }
}

TEST(Alignment, CoincidentPositionsAreDegenerate) {
  const std::vector<Vec3> same(10, Vec3(1, 2, 3));
  EXPECT_THROW(fit_alignment(same, same, {}, {}, {}), Error);
  AlignOptions o;
  o.mode = AlignMode::Se3;
  EXPECT_THROW(fit_alignment(same, same, {}, {}, o), Error);
}

TEST(Alignment, CollinearPositionsAreDegenerateForARotationFromPositions) {
  std::vector<Vec3> line;
  for (int i = 0; i < 10; ++i) line.emplace_back(0.1 * i, 0.2 * i, -0.05 * i);
  try {
    fit_alignment(line, line, {}, {}, {});
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("collinear"), std::string::npos) << e.what();
  }
  // From orientations the same positions are fine.
  AlignOptions o;
  o.rotation = RotationSource::Orientations;
  const std::vector<Mat33> I(line.size(), Mat33::Identity());
  const Sim3 S = fit_alignment(line, line, I, I, o);
  EXPECT_NEAR(S.s, 1.0, 1e-12);
}

TEST(Alignment, RotationAngle) {
  EXPECT_NEAR(rotation_angle_deg(Eigen::AngleAxisd(0.3, Vec3::UnitZ()).toRotationMatrix()), 0.3 * 180 / M_PI, 1e-12);
  EXPECT_NEAR(rotation_angle_deg(Eigen::AngleAxisd(M_PI, Vec3(1, 1, 0).normalized()).toRotationMatrix()), 180.0, 1e-6);
  EXPECT_NEAR(rotation_angle_deg(Mat33::Identity()), 0.0, 1e-12);
}

TEST(Alignment, ScaleDoesNotLeakIntoOrientations) {
  Sim3 S;
  S.s = 4.0;
  S.R = Eigen::AngleAxisd(0.5, Vec3::UnitY()).toRotationMatrix();
  const SE3 T(Quat(Eigen::AngleAxisd(0.2, Vec3::UnitX())), Vec3(1, 0, 0));
  const SE3 out = S.apply(T);
  EXPECT_LT((out.rotation() - S.R * T.rotation()).norm(), 1e-12);
  EXPECT_LT((out.translation() - 4.0 * (S.R * Vec3(1, 0, 0))).norm(), 1e-12);
}
