#include "optimize/schur_bundle_adjuster.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "optimize/trust_region.h"
#include "optimize/whitened_reprojection.h"

namespace darkslam::optimize {
namespace {

using Mat63 = Eigen::Matrix<double, 6, 3>;
using Mat66 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

struct Pose {
  Quat q;  // c <- w, unit
  Vec3 t;
};

// The residual of observation ob at pose (R_c_w: pose.q as a matrix).
bool residual(const Mat33& R_c_w, const Pose& pose, const Vec3& p_w, const BAObservation& ob,
              const PinholeIntrinsics& k, bool jacobians, WhitenedResidual& out) {
  return whitened_residual(R_c_w, pose.t, p_w, ob.px, ob.inv_sigma2, k, jacobians, out);
}

// The inverse of a point's 3x3 block, or its pseudo-inverse when the point is not fixed in all
// directions (one observation left after the outliers, rays nearly parallel): its step then
// stays in the directions the observations fix, as Ceres' Schur eliminator does.
Mat33 psd_inverse(const Mat33& m) {
  const Eigen::SelfAdjointEigenSolver<Mat33> es(m);
  const Vec3& e = es.eigenvalues();
  const double tol = std::numeric_limits<double>::epsilon() * 3 * std::max(e.cwiseAbs().maxCoeff(), 1e-300);
  Vec3 inv;
  for (int c = 0; c < 3; ++c) inv[c] = e[c] > tol ? 1.0 / e[c] : 0.0;
  return es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose();
}

class Solver {
 public:
  Solver(std::vector<BAKeyframe>& kfs, std::vector<BAPoint>& pts, const std::vector<BAObservation>& obs,
         const std::vector<bool>& outlier, const PinholeIntrinsics& k, bool robust, double huber_delta,
         size_t max_stored_block_bytes)
      : kfs_(kfs), pts_(pts), obs_(obs), k_(k), robust_(robust), a_(huber_delta) {
    pose_var_.assign(kfs.size(), -1);
    point_var_.assign(pts.size(), -1);
    for (size_t i = 0; i < obs.size(); ++i) {
      if (outlier[i]) continue;
      active_.push_back(i);
      const auto& ob = obs[i];
      if (!kfs[ob.keyframe].fixed && pose_var_[ob.keyframe] < 0) pose_var_[ob.keyframe] = n_poses_++;
      if (point_var_[ob.point] < 0) point_var_[ob.point] = n_points_++;
    }
    if (n_poses_ > static_cast<int>(SchurBaLimits::kMaxPoses))
      throw std::invalid_argument("schur_bundle_adjust: too many free poses for the dense reduced system");
    poses_.resize(kfs.size());
    for (size_t i = 0; i < kfs.size(); ++i) poses_[i] = {kfs[i].T_c_w.quat(), kfs[i].T_c_w.translation()};
    point_obs_start_.assign(static_cast<size_t>(n_points_) + 1, 0);
    for (size_t a : active_) ++point_obs_start_[static_cast<size_t>(point_var_[obs[a].point]) + 1];
    for (size_t j = 0; j < static_cast<size_t>(n_points_); ++j) point_obs_start_[j + 1] += point_obs_start_[j];
    point_obs_.resize(active_.size());
    std::vector<size_t> fill(point_obs_start_.begin(), point_obs_start_.end() - 1);
    for (size_t n = 0; n < active_.size(); ++n) point_obs_[fill[static_cast<size_t>(point_var_[obs[active_[n]].point])]++] = n;
    store_blocks_ = active_.size() * sizeof(Mat63) <= max_stored_block_bytes;
    if (store_blocks_) W_.resize(active_.size());
  }

  void run(int max_iterations, const std::atomic<bool>* abort) {
    if (active_.empty()) return;
    double cost = 0;
    if (!linearize(cost)) return;
    lm::TrustRegion region;
    bool first = true;
    for (int it = 0; it < max_iterations; ++it) {
      if (abort && abort->load()) return;
      if (first) compute_scaling(), first = false;
      const double lambda = region.lambda();
      std::vector<Vec6> dp;
      std::vector<Vec3> dl;
      double model_decrease = 0;
      bool ok = solve(lambda, dp, dl, model_decrease);
      if (ok) {
        double step2 = 0, x2 = 0;
        for (const auto& d : dp) step2 += d.squaredNorm();
        for (const auto& d : dl) step2 += d.squaredNorm();
        for (size_t i = 0; i < kfs_.size(); ++i)
          if (pose_var_[i] >= 0) x2 += poses_[i].q.coeffs().squaredNorm() + poses_[i].t.squaredNorm();
        for (size_t j = 0; j < pts_.size(); ++j)
          if (point_var_[j] >= 0) x2 += pts_[j].p_w.squaredNorm();
        if (lm::step_is_negligible(step2, x2)) return;
      }
      const std::vector<Pose> old_poses = ok ? poses_ : std::vector<Pose>{};
      std::vector<Vec3> old_points;
      double new_cost = 0;
      if (ok && model_decrease > 0) {
        old_points.reserve(static_cast<size_t>(n_points_));
        for (size_t j = 0; j < pts_.size(); ++j)
          if (point_var_[j] >= 0) old_points.push_back(pts_[j].p_w);
        apply(dp, dl);
        ok = evaluate(new_cost);
      } else {
        ok = false;
      }
      if (ok && lm::cost_change_is_negligible(cost, new_cost)) {
        restore(old_poses, old_points);
        return;
      }
      const double quality = ok ? (cost - new_cost) / model_decrease : -1.0;
      if (ok && lm::TrustRegion::accepts(quality)) {
        region.accepted(quality);
        if (!linearize(cost)) return;
      } else {
        if (!old_points.empty() || !old_poses.empty()) restore(old_poses, old_points);
        if (!region.refused()) return;
      }
    }
  }

  void write_back() {
    for (size_t i = 0; i < kfs_.size(); ++i)
      if (pose_var_[i] >= 0) kfs_[i].T_c_w = SE3(poses_[i].q, poses_[i].t);
  }

 private:
  // Every keyframe's rotation matrix at the current values (residual()'s R_c_w).
  void rotations(std::vector<Mat33>& R) const {
    R.resize(kfs_.size());
    for (size_t i = 0; i < kfs_.size(); ++i) R[i] = poses_[i].q.toRotationMatrix();
  }

  // Cost at the current values; false when a residual cannot be evaluated.
  bool evaluate(double& cost) const {
    cost = 0;
    WhitenedResidual res;
    std::vector<Mat33> R;
    rotations(R);
    for (size_t a : active_) {
      const auto& ob = obs_[a];
      if (!residual(R[ob.keyframe], poses_[ob.keyframe], pts_[ob.point].p_w, ob, k_, false, res)) return false;
      double rho, w;
      lm::huber(res.r.squaredNorm(), a_, robust_, rho, w);
      cost += 0.5 * rho;
    }
    return true;
  }

  // Cost, gradient and the Gauss-Newton blocks (weighted as Ceres' corrector does for Huber).
  bool linearize(double& cost) {
    cost = 0;
    U_.assign(static_cast<size_t>(n_poses_), Mat66::Zero());
    gp_.assign(static_cast<size_t>(n_poses_), Vec6::Zero());
    V_.assign(static_cast<size_t>(n_points_), Mat33::Zero());
    gl_.assign(static_cast<size_t>(n_points_), Vec3::Zero());
    rotations(R_);
    WhitenedResidual res;
    for (size_t n = 0; n < active_.size(); ++n) {
      const auto& ob = obs_[active_[n]];
      if (!residual(R_[ob.keyframe], poses_[ob.keyframe], pts_[ob.point].p_w, ob, k_, true, res)) return false;
      double rho, w;
      lm::huber(res.r.squaredNorm(), a_, robust_, rho, w);
      cost += 0.5 * rho;
      const size_t j = static_cast<size_t>(point_var_[ob.point]);
      V_[j].noalias() += w * res.J_point.transpose() * res.J_point;
      gl_[j].noalias() += w * res.J_point.transpose() * res.r;
      const int i = pose_var_[ob.keyframe];
      if (i < 0) continue;
      U_[static_cast<size_t>(i)].noalias() += w * res.J_pose.transpose() * res.J_pose;
      gp_[static_cast<size_t>(i)].noalias() += w * res.J_pose.transpose() * res.r;
      if (store_blocks_) W_[n].noalias() = w * res.J_pose.transpose() * res.J_point;
    }
    return true;
  }

  // w J_pose^T J_point of active observation n (a free pose) at the linearization point, where
  // the values are whenever solve() runs: kept from linearize(), or computed again with the same
  // operations (the same numbers) when the problem is too large to keep them
  // (BAOptions::schur_max_stored_block_bytes).
  Mat63 pose_point_block(size_t n) const {
    if (store_blocks_) return W_[n];
    const auto& ob = obs_[active_[n]];
    WhitenedResidual res;
    residual(R_[ob.keyframe], poses_[ob.keyframe], pts_[ob.point].p_w, ob, k_, true, res);  // as in linearize()
    double rho, w;
    lm::huber(res.r.squaredNorm(), a_, robust_, rho, w);
    Mat63 W;
    W.noalias() = w * res.J_pose.transpose() * res.J_point;
    return W;
  }

  // Ceres' Jacobi scaling, from the first linearization.
  void compute_scaling() {
    pose_scale_.assign(static_cast<size_t>(n_poses_), Vec6::Zero());
    point_scale_.assign(static_cast<size_t>(n_points_), Vec3::Zero());
    for (size_t i = 0; i < U_.size(); ++i)
      for (int c = 0; c < 6; ++c) pose_scale_[i][c] = lm::jacobi_scale(U_[i](c, c));
    for (size_t j = 0; j < V_.size(); ++j)
      for (int c = 0; c < 3; ++c) point_scale_[j][c] = lm::jacobi_scale(V_[j](c, c));
  }
  // (H + lambda D) [dp; dl] = -g through the Schur complement of the points.
  bool solve(double lambda, std::vector<Vec6>& dp, std::vector<Vec3>& dl, double& model_decrease) {
    const Eigen::Index n = 6 * n_poses_;
    Eigen::MatrixXd S = Eigen::MatrixXd::Zero(n, n);
    Eigen::VectorXd rhs(n);
    std::vector<Vec6> Dp(static_cast<size_t>(n_poses_));
    for (size_t i = 0; i < U_.size(); ++i) {
      Mat66 Ui = U_[i];
      for (int c = 0; c < 6; ++c) Dp[i][c] = lm::lm_diagonal(U_[i](c, c), pose_scale_[i][c]), Ui(c, c) += lambda * Dp[i][c];
      S.block<6, 6>(6 * static_cast<Eigen::Index>(i), 6 * static_cast<Eigen::Index>(i)) = Ui;
      rhs.segment<6>(6 * static_cast<Eigen::Index>(i)) = -gp_[i];
    }
    std::vector<Mat33> Vinv(static_cast<size_t>(n_points_));
    std::vector<Vec3> Dl(static_cast<size_t>(n_points_));
    std::vector<Mat63> Y, W;  // per observation of point j (free poses only)
    std::vector<int> pose_of;
    for (size_t j = 0; j < static_cast<size_t>(n_points_); ++j) {
      Mat33 Vj = V_[j];
      for (int c = 0; c < 3; ++c) Dl[j][c] = lm::lm_diagonal(V_[j](c, c), point_scale_[j][c]), Vj(c, c) += lambda * Dl[j][c];
      Vinv[j] = psd_inverse(Vj);
      const size_t b = point_obs_start_[j], e = point_obs_start_[j + 1];
      Y.clear(), W.clear(), pose_of.clear();
      for (size_t u = b; u < e; ++u) {
        const size_t na = point_obs_[u];
        const int ia = pose_var_[obs_[active_[na]].keyframe];
        if (ia < 0) continue;
        pose_of.push_back(ia);
        W.push_back(pose_point_block(na));
        Y.push_back(W.back() * Vinv[j]);
        rhs.segment<6>(6 * ia).noalias() += Y.back() * gl_[j];
      }
      for (size_t u = 0; u < Y.size(); ++u) {
        for (size_t v = 0; v < Y.size(); ++v) {
          if (pose_of[v] < pose_of[u]) continue;
          S.block<6, 6>(6 * pose_of[u], 6 * pose_of[v]).noalias() -= Y[u] * W[v].transpose();
        }
      }
    }
    Eigen::VectorXd x(n);
    if (n > 0) {
      const Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>, Eigen::Upper> llt(S);  // in place; the upper blocks were filled
      if (llt.info() != Eigen::Success) return false;
      x = llt.solve(rhs);
      if (!x.allFinite()) return false;
    }
    dp.assign(static_cast<size_t>(n_poses_), Vec6::Zero());
    for (size_t i = 0; i < dp.size(); ++i) dp[i] = x.segment<6>(6 * static_cast<Eigen::Index>(i));
    dl.assign(static_cast<size_t>(n_points_), Vec3::Zero());
    for (size_t j = 0; j < dl.size(); ++j) {
      Vec3 r = -gl_[j];
      for (size_t u = point_obs_start_[j]; u < point_obs_start_[j + 1]; ++u) {
        const size_t na = point_obs_[u];
        const int ia = pose_var_[obs_[active_[na]].keyframe];
        if (ia >= 0) r.noalias() -= pose_point_block(na).transpose() * dp[static_cast<size_t>(ia)];
      }
      dl[j] = Vinv[j] * r;
      if (!dl[j].allFinite()) return false;
    }
    // Model decrease -(g.d + d.H.d / 2) = (-g.d + lambda d.D.d) / 2 for the solved step.
    double gd = 0, dDd = 0;
    for (size_t i = 0; i < dp.size(); ++i) gd += gp_[i].dot(dp[i]), dDd += (Dp[i].array() * dp[i].array().square()).sum();
    for (size_t j = 0; j < dl.size(); ++j) gd += gl_[j].dot(dl[j]), dDd += (Dl[j].array() * dl[j].array().square()).sum();
    model_decrease = 0.5 * (-gd + lambda * dDd);
    return true;
  }

  void apply(const std::vector<Vec6>& dp, const std::vector<Vec3>& dl) {
    for (size_t i = 0; i < kfs_.size(); ++i) {
      const int v = pose_var_[i];
      if (v < 0) continue;
      poses_[i].q = lm::quat_plus(poses_[i].q, dp[static_cast<size_t>(v)].head<3>());
      poses_[i].t += dp[static_cast<size_t>(v)].tail<3>();
    }
    for (size_t j = 0; j < pts_.size(); ++j)
      if (point_var_[j] >= 0) pts_[j].p_w += dl[static_cast<size_t>(point_var_[j])];
  }

  void restore(const std::vector<Pose>& poses, const std::vector<Vec3>& points) {
    if (!poses.empty()) poses_ = poses;
    if (points.empty()) return;
    size_t n = 0;
    for (size_t j = 0; j < pts_.size(); ++j)
      if (point_var_[j] >= 0) pts_[j].p_w = points[n++];
  }

  std::vector<BAKeyframe>& kfs_;
  std::vector<BAPoint>& pts_;
  const std::vector<BAObservation>& obs_;
  PinholeIntrinsics k_;
  bool robust_;
  double a_;
  std::vector<size_t> active_;      // observation indices in the problem
  std::vector<int> pose_var_, point_var_;
  int n_poses_ = 0, n_points_ = 0;
  std::vector<Pose> poses_;         // every keyframe's, the fixed ones too
  std::vector<size_t> point_obs_start_, point_obs_;  // CSR: point -> positions in active_
  std::vector<Mat66> U_;
  std::vector<Vec6> gp_, pose_scale_;
  std::vector<Mat33> V_;
  std::vector<Vec3> gl_, point_scale_;
  std::vector<Mat33> R_;            // every keyframe's rotation at the linearization point
  bool store_blocks_ = true;
  std::vector<Mat63> W_;            // per active observation (free pose), when store_blocks_
};

}  // namespace

BAResult schur_bundle_adjust(std::vector<BAKeyframe>& keyframes, std::vector<BAPoint>& points,
                             const std::vector<BAObservation>& obs, const PinholeIntrinsics& k, const BAOptions& o) {
  BAResult result;
  result.outlier.assign(obs.size(), false);
  if (obs.empty() || keyframes.empty()) return result;
  auto rms = [&] { return inlier_rms_px(keyframes, points, obs, result.outlier, k); };
  result.initial_rms_px = rms();
  const int passes = o.second_pass ? 2 : 1;
  for (int pass = 0; pass < passes; ++pass) {
    Solver solver(keyframes, points, obs, result.outlier, k, pass == 0, o.huber_delta, o.schur_max_stored_block_bytes);
    solver.run(pass == 0 ? o.iterations_first : o.iterations_second, o.abort);
    solver.write_back();
    if (o.abort && o.abort->load()) {
      result.aborted = true;
      break;
    }
    for (size_t i = 0; i < obs.size(); ++i) {
      bool behind;
      const double c = reprojection_chi2(keyframes[obs[i].keyframe], points[obs[i].point], obs[i], k, behind);
      result.outlier[i] = behind || c > o.chi2_threshold;
    }
  }
  result.n_outliers = 0;
  for (bool out : result.outlier) result.n_outliers += out;
  result.final_rms_px = rms();
  return result;
}

}  // namespace darkslam::optimize
