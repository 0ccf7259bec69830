// The analytic reprojection Jacobians against Ceres' automatic differentiation of the same
// residual.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <memory>
#include <random>

#include "optimize/reprojection_error.h"

using namespace darkslam::optimize;

namespace {

struct Evaluation {
  double r[2];
  double jq[8], jt[6], jp[6];
};

Evaluation evaluate(const ceres::CostFunction& f, const double* q, const double* t, const double* p, bool with_point) {
  Evaluation e{};
  const double* params[3] = {q, t, p};
  double* jac[3] = {e.jq, e.jt, with_point ? e.jp : nullptr};
  EXPECT_TRUE(f.Evaluate(params, e.r, jac));
  return e;
}

void expect_near(const double* a, const double* b, int n, const char* what) {
  for (int i = 0; i < n; ++i) {
    EXPECT_NEAR(a[i], b[i], 1e-9 * (1.0 + std::abs(b[i]))) << what << "[" << i << "]";
  }
}

}  // namespace

TEST(AnalyticReprojection, MatchesAutomaticDifferentiation) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  const PinholeIntrinsics k{517.3, 516.5, 318.6, 255.3};
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::Vector4d qv(n(rng), n(rng), n(rng), n(rng));
    qv.normalize();
    // Ceres evaluates at quaternions off the unit sphere too (before the manifold's plus
    // renormalizes): the derivative is of the same expression, so it must agree there as well.
    if (trial % 3 == 0) qv *= 1.0 + 0.05 * n(rng);
    const double q[4] = {qv[0], qv[1], qv[2], qv[3]};
    const double t[3] = {0.3 * n(rng), 0.3 * n(rng), 0.3 * n(rng)};
    // A point in front of the camera: p_w = R^T (p_c - t) with p_c at positive depth.
    const Eigen::Quaterniond rot(qv[3], qv[0], qv[1], qv[2]);
    const Eigen::Vector3d p_c(n(rng), n(rng), 2.0 + std::abs(3.0 * n(rng)));
    const Eigen::Vector3d p_w = rot.normalized().conjugate() * (p_c - Eigen::Vector3d(t[0], t[1], t[2]));
    const double p[3] = {p_w[0], p_w[1], p_w[2]};
    const double u = 320 + 50 * n(rng), v = 240 + 50 * n(rng), inv_sigma = 1.0 / (1.0 + std::abs(n(rng)));

    std::unique_ptr<ceres::CostFunction> analytic(ReprojectionError::create(u, v, inv_sigma, k));
    std::unique_ptr<ceres::CostFunction> autodiff(ReprojectionError::create_autodiff(u, v, inv_sigma, k));
    const Evaluation a = evaluate(*analytic, q, t, p, true), b = evaluate(*autodiff, q, t, p, true);
    expect_near(a.r, b.r, 2, "residual");
    expect_near(a.jq, b.jq, 8, "d/dq");
    expect_near(a.jt, b.jt, 6, "d/dt");
    expect_near(a.jp, b.jp, 6, "d/dp");

    std::unique_ptr<ceres::CostFunction> pose_a(PoseOnlyReprojectionError::create(u, v, inv_sigma, p, k));
    std::unique_ptr<ceres::CostFunction> pose_b(PoseOnlyReprojectionError::create_autodiff(u, v, inv_sigma, p, k));
    ASSERT_EQ(pose_a->parameter_block_sizes(), pose_b->parameter_block_sizes());
    const Evaluation c = evaluate(*pose_a, q, t, nullptr, false), d = evaluate(*pose_b, q, t, nullptr, false);
    expect_near(c.r, d.r, 2, "pose-only residual");
    expect_near(c.jq, d.jq, 8, "pose-only d/dq");
    expect_near(c.jt, d.jt, 6, "pose-only d/dt");
  }
}

TEST(AnalyticReprojection, ResidualsWithoutJacobians) {
  const PinholeIntrinsics k{500, 500, 320, 240};
  std::unique_ptr<ceres::CostFunction> f(ReprojectionError::create(330, 250, 0.5, k));
  const double q[4] = {0, 0, 0, 1}, t[3] = {0, 0, 0}, p[3] = {0.02, 0.02, 1.0};
  const double* params[3] = {q, t, p};
  double r[2];
  ASSERT_TRUE(f->Evaluate(params, r, nullptr));
  EXPECT_DOUBLE_EQ(r[0], 0.0);  // 500 * 0.02 + 320 = 330
  EXPECT_DOUBLE_EQ(r[1], 0.0);
}
