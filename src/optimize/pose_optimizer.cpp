#include "optimize/pose_optimizer.h"

#include <ceres/ceres.h>

#include <cmath>

namespace darkslam::optimize {

PoseOptimizerResult optimize_pose(SE3& T_c_w, const std::vector<PoseObservation>& obs,
                                  const PinholeIntrinsics& k, const PoseOptimizerOptions& o) {
  PoseOptimizerResult result;
  result.outlier.assign(obs.size(), false);
  if (obs.empty()) return result;
  double q[4] = {T_c_w.quat().x(), T_c_w.quat().y(), T_c_w.quat().z(), T_c_w.quat().w()};
  double t[3] = {T_c_w.translation().x(), T_c_w.translation().y(), T_c_w.translation().z()};

  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = o.iterations_per_round;
  solver.num_threads = 1;
  solver.logging_type = ceres::SILENT;

  for (int round = 0; round < o.rounds; ++round) {
    ceres::Problem::Options popt;
    popt.manifold_ownership = ceres::TAKE_OWNERSHIP;
    ceres::Problem problem(popt);
    problem.AddParameterBlock(q, 4, new ceres::EigenQuaternionManifold());
    problem.AddParameterBlock(t, 3);
    int used = 0;
    for (size_t i = 0; i < obs.size(); ++i) {
      if (result.outlier[i]) continue;
      const double* p = obs[i].p_w.data();
      // The last round runs without the robust kernel, as ORB-SLAM2 does, once outliers are out.
      ceres::LossFunction* loss = round < o.rounds - 1 ? new ceres::HuberLoss(o.huber_delta) : nullptr;
      problem.AddResidualBlock(
          PoseOnlyReprojectionError::create(obs[i].px.x(), obs[i].px.y(), std::sqrt(obs[i].inv_sigma2), p, k), loss, q, t);
      ++used;
    }
    if (used < 3) break;
    ceres::Solver::Summary summary;
    ceres::Solve(solver, &problem, &summary);

    const SE3 T(Quat(q[3], q[0], q[1], q[2]), Vec3(t[0], t[1], t[2]));
    for (size_t i = 0; i < obs.size(); ++i) {
      const Vec3 p_c = T * obs[i].p_w;
      if (p_c.z() <= 0) {
        result.outlier[i] = true;
        continue;
      }
      const Vec2 uv(k.fx * p_c.x() / p_c.z() + k.cx, k.fy * p_c.y() / p_c.z() + k.cy);
      const double chi2 = (uv - obs[i].px).squaredNorm() * obs[i].inv_sigma2;
      result.outlier[i] = chi2 > o.chi2_threshold;  // an outlier may come back in a later round
    }
  }
  T_c_w = SE3(Quat(q[3], q[0], q[1], q[2]), Vec3(t[0], t[1], t[2]));
  result.n_inliers = 0;
  for (bool out : result.outlier) result.n_inliers += !out;
  return result;
}

}  // namespace darkslam::optimize
