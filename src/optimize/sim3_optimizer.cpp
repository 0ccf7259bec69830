#include "optimize/sim3_optimizer.h"

#include <ceres/ceres.h>

#include <cmath>

#include "optimize/sim3_residuals.h"

namespace darkslam::optimize {

namespace {

// Camera 2's point seen in image 1 and camera 1's point seen in image 2 (ORB-SLAM2's
// EdgeSim3ProjectXYZ and EdgeInverseSim3ProjectXYZ), whitened by the keypoint sigmas.
class Sim3MatchError {
 public:
  Sim3MatchError(const Sim3Match& m, const PinholeIntrinsics& k)
      : m_(m), inv_sigma1_(std::sqrt(m.inv_sigma2_1)), inv_sigma2_(std::sqrt(m.inv_sigma2_2)), k_(k) {}

  template <typename T>
  bool operator()(const T* q, const T* t, const T* log_s, T* r) const {
    const Sim3T<T> S_1_2 = Sim3T<T>::from(q, t, log_s);
    const Eigen::Matrix<T, 3, 1> p1 = S_1_2 * m_.p2_c.cast<T>();
    const Eigen::Matrix<T, 3, 1> p2 = S_1_2.inverse() * m_.p1_c.cast<T>();
    r[0] = (T(k_.fx) * p1.x() / p1.z() + T(k_.cx) - T(m_.px1.x())) * T(inv_sigma1_);
    r[1] = (T(k_.fy) * p1.y() / p1.z() + T(k_.cy) - T(m_.px1.y())) * T(inv_sigma1_);
    r[2] = (T(k_.fx) * p2.x() / p2.z() + T(k_.cx) - T(m_.px2.x())) * T(inv_sigma2_);
    r[3] = (T(k_.fy) * p2.y() / p2.z() + T(k_.cy) - T(m_.px2.y())) * T(inv_sigma2_);
    return true;
  }

 private:
  Sim3Match m_;
  double inv_sigma1_, inv_sigma2_;
  PinholeIntrinsics k_;
};

// Chi-square of each side; a point behind either camera counts as infinitely wrong.
bool within(const Sim3& S_1_2, const Sim3Match& m, const PinholeIntrinsics& k, double chi2) {
  const Vec3 p1 = S_1_2 * m.p2_c;
  const Vec3 p2 = S_1_2.inverse() * m.p1_c;
  if (p1.z() <= 0 || p2.z() <= 0) return false;
  const Vec2 uv1(k.fx * p1.x() / p1.z() + k.cx, k.fy * p1.y() / p1.z() + k.cy);
  const Vec2 uv2(k.fx * p2.x() / p2.z() + k.cx, k.fy * p2.y() / p2.z() + k.cy);
  return (uv1 - m.px1).squaredNorm() * m.inv_sigma2_1 < chi2 && (uv2 - m.px2).squaredNorm() * m.inv_sigma2_2 < chi2;
}

}  // namespace

Sim3OptimizerResult optimize_sim3(Sim3& S_1_2, const std::vector<Sim3Match>& matches, const PinholeIntrinsics& k,
                                  const Sim3OptimizerOptions& o) {
  Sim3OptimizerResult result;
  result.outlier.assign(matches.size(), false);
  if (matches.empty()) return result;
  Sim3Params params(S_1_2);
  for (int pass = 0; pass < 2; ++pass) {
    ceres::Problem problem;
    problem.AddParameterBlock(params.q, 4, new ceres::EigenQuaternionManifold());
    int used = 0;
    for (size_t i = 0; i < matches.size(); ++i) {
      if (result.outlier[i]) continue;
      auto* cost = new ceres::AutoDiffCostFunction<Sim3MatchError, 4, 4, 3, 1>(new Sim3MatchError(matches[i], k));
      problem.AddResidualBlock(cost, new ceres::HuberLoss(std::sqrt(o.chi2_threshold)), params.q, params.t,
                               params.log_s);
      ++used;
    }
    if (used < 3) break;
    ceres::Solver::Options solver;
    solver.linear_solver_type = ceres::DENSE_QR;
    solver.max_num_iterations = pass == 0 ? o.iterations_first : o.iterations_second;
    solver.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(solver, &problem, &summary);
    const Sim3 S = params.value();
    for (size_t i = 0; i < matches.size(); ++i) result.outlier[i] = !within(S, matches[i], k, o.chi2_threshold);
  }
  S_1_2 = params.value();
  for (bool out : result.outlier) result.n_inliers += !out;
  return result;
}

}  // namespace darkslam::optimize
