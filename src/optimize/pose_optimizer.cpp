#include "optimize/pose_optimizer.h"

#include <ceres/ceres.h>

#include <Eigen/Cholesky>

#include <cmath>

#include "optimize/trust_region.h"
#include "optimize/whitened_reprojection.h"

namespace darkslam::optimize {
namespace {

using Mat66 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

// Levenberg-Marquardt on one pose against fixed points, with Ceres' trust region, Jacobi
// scaling and stopping rules (trust_region.h), so that it takes the steps Ceres' DENSE_QR solve
// takes on the same problem, without building a Ceres problem per round.
class PoseSolver {
 public:
  PoseSolver(const std::vector<PoseObservation>& obs, const std::vector<bool>& outlier, const PinholeIntrinsics& k,
             bool robust, double huber_delta)
      : obs_(obs), k_(k), robust_(robust), a_(huber_delta) {
    for (size_t i = 0; i < obs.size(); ++i)
      if (!outlier[i]) active_.push_back(i);
  }
  size_t size() const { return active_.size(); }

  void run(Quat& q, Vec3& t, int max_iterations) {
    double cost = 0;
    if (!linearize(q, t, cost)) return;
    Vec6 scale;
    for (int c = 0; c < 6; ++c) scale[c] = lm::jacobi_scale(H_(c, c));
    lm::TrustRegion region;
    for (int it = 0; it < max_iterations; ++it) {
      const double lambda = region.lambda();
      Vec6 D, dx;
      Mat66 A = H_;
      for (int c = 0; c < 6; ++c) D[c] = lm::lm_diagonal(H_(c, c), scale[c]), A(c, c) += lambda * D[c];
      const Eigen::LLT<Mat66> llt(A);
      bool ok = llt.info() == Eigen::Success;
      if (ok) dx = llt.solve(-g_), ok = dx.allFinite();
      if (ok && lm::step_is_negligible(dx.squaredNorm(), q.coeffs().squaredNorm() + t.squaredNorm())) return;
      const double model_decrease = ok ? 0.5 * (-g_.dot(dx) + lambda * (D.array() * dx.array().square()).sum()) : 0.0;
      const Quat q_new = ok ? lm::quat_plus(q, dx.head<3>()) : q;
      const Vec3 t_new = t + (ok ? Vec3(dx.tail<3>()) : Vec3::Zero());
      double new_cost = 0;
      ok = ok && model_decrease > 0 && evaluate(q_new, t_new, new_cost);
      if (ok && lm::cost_change_is_negligible(cost, new_cost)) return;
      const double quality = ok ? (cost - new_cost) / model_decrease : -1.0;
      if (ok && lm::TrustRegion::accepts(quality)) {
        region.accepted(quality);
        q = q_new, t = t_new;
        if (!linearize(q, t, cost)) return;
      } else if (!region.refused()) {
        return;
      }
    }
  }

 private:
  bool evaluate(const Quat& q, const Vec3& t, double& cost) const {
    const Mat33 R = q.toRotationMatrix();
    WhitenedResidual res;
    cost = 0;
    for (size_t i : active_) {
      if (!whitened_residual(R, t, obs_[i].p_w, obs_[i].px, obs_[i].inv_sigma2, k_, false, res)) return false;
      double rho, w;
      lm::huber(res.r.squaredNorm(), a_, robust_, rho, w);
      cost += 0.5 * rho;
    }
    return true;
  }

  bool linearize(const Quat& q, const Vec3& t, double& cost) {
    const Mat33 R = q.toRotationMatrix();
    WhitenedResidual res;
    cost = 0;
    H_.setZero();
    g_.setZero();
    for (size_t i : active_) {
      if (!whitened_residual(R, t, obs_[i].p_w, obs_[i].px, obs_[i].inv_sigma2, k_, true, res)) return false;
      double rho, w;
      lm::huber(res.r.squaredNorm(), a_, robust_, rho, w);
      cost += 0.5 * rho;
      H_.noalias() += w * res.J_pose.transpose() * res.J_pose;
      g_.noalias() += w * res.J_pose.transpose() * res.r;
    }
    return true;
  }

  const std::vector<PoseObservation>& obs_;
  PinholeIntrinsics k_;
  bool robust_;
  double a_;
  std::vector<size_t> active_;
  Mat66 H_;
  Vec6 g_;
};

// Re-classifies every observation by its chi-square error at T (an outlier may come back).
void classify(const SE3& T, const std::vector<PoseObservation>& obs, const PinholeIntrinsics& k, double chi2_threshold,
              std::vector<bool>& outlier) {
  for (size_t i = 0; i < obs.size(); ++i) {
    const Vec3 p_c = T * obs[i].p_w;
    if (p_c.z() <= 0) {
      outlier[i] = true;
      continue;
    }
    const Vec2 uv(k.fx * p_c.x() / p_c.z() + k.cx, k.fy * p_c.y() / p_c.z() + k.cy);
    outlier[i] = (uv - obs[i].px).squaredNorm() * obs[i].inv_sigma2 > chi2_threshold;
  }
}

int count_inliers(const std::vector<bool>& outlier) {
  int n = 0;
  for (bool out : outlier) n += !out;
  return n;
}

}  // namespace

PoseOptimizerResult optimize_pose(SE3& T_c_w, const std::vector<PoseObservation>& obs, const PinholeIntrinsics& k,
                                  const PoseOptimizerOptions& o) {
  PoseOptimizerResult result;
  result.outlier.assign(obs.size(), false);
  if (obs.empty()) return result;
  Quat q = T_c_w.quat();
  Vec3 t = T_c_w.translation();
  for (int round = 0; round < o.rounds; ++round) {
    // The last round runs without the robust kernel, as ORB-SLAM2 does, once outliers are out.
    PoseSolver solver(obs, result.outlier, k, round < o.rounds - 1, o.huber_delta);
    if (solver.size() < 3) break;
    solver.run(q, t, o.iterations_per_round);
    classify(SE3(q, t), obs, k, o.chi2_threshold, result.outlier);
  }
  T_c_w = SE3(q, t);
  result.n_inliers = count_inliers(result.outlier);
  return result;
}

PoseOptimizerResult optimize_pose_ceres(SE3& T_c_w, const std::vector<PoseObservation>& obs, const PinholeIntrinsics& k,
                                        const PoseOptimizerOptions& o) {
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

    classify(SE3(Quat(q[3], q[0], q[1], q[2]), Vec3(t[0], t[1], t[2])), obs, k, o.chi2_threshold, result.outlier);
  }
  T_c_w = SE3(Quat(q[3], q[0], q[1], q[2]), Vec3(t[0], t[1], t[2]));
  result.n_inliers = count_inliers(result.outlier);
  return result;
}

}  // namespace darkslam::optimize
