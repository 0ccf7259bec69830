#include "optimize/bundle_adjuster.h"

#include "optimize/schur_bundle_adjuster.h"

#include <ceres/ceres.h>

#include <cmath>

namespace darkslam::optimize {

namespace {

class AbortCallback : public ceres::IterationCallback {
 public:
  explicit AbortCallback(const std::atomic<bool>* flag) : flag_(flag) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return flag_ && flag_->load() ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
  }

 private:
  const std::atomic<bool>* flag_;
};

}  // namespace

double reprojection_chi2(const BAKeyframe& kf, const BAPoint& pt, const BAObservation& ob, const PinholeIntrinsics& k,
                         bool& behind) {
  const Vec3 p_c = kf.T_c_w * pt.p_w;
  behind = p_c.z() <= 0;
  if (behind) return 1e12;
  const Vec2 uv(k.fx * p_c.x() / p_c.z() + k.cx, k.fy * p_c.y() / p_c.z() + k.cy);
  return (uv - ob.px).squaredNorm() * ob.inv_sigma2;
}

double inlier_rms_px(const std::vector<BAKeyframe>& keyframes, const std::vector<BAPoint>& points,
                     const std::vector<BAObservation>& obs, const std::vector<bool>& outlier, const PinholeIntrinsics& k) {
  double sum = 0;
  int n = 0;
  for (size_t i = 0; i < obs.size(); ++i) {
    if (outlier[i]) continue;
    bool behind;
    const double c = reprojection_chi2(keyframes[obs[i].keyframe], points[obs[i].point], obs[i], k, behind);
    if (behind) continue;
    sum += c, ++n;
  }
  return n ? std::sqrt(sum / n) : 0.0;
}

BAResult bundle_adjust(std::vector<BAKeyframe>& keyframes, std::vector<BAPoint>& points,
                       const std::vector<BAObservation>& obs, const PinholeIntrinsics& k, const BAOptions& o) {
  if (o.solver == BaSolver::Schur) {
    size_t free_poses = 0;
    for (const auto& kf : keyframes) free_poses += !kf.fixed;
    if (free_poses <= SchurBaLimits::kMaxPoses) return schur_bundle_adjust(keyframes, points, obs, k, o);
  }
  BAResult result;
  result.outlier.assign(obs.size(), false);
  if (obs.empty() || keyframes.empty()) return result;

  // Parameter storage: q (x y z w) and t per keyframe.
  std::vector<std::array<double, 4>> q(keyframes.size());
  std::vector<std::array<double, 3>> t(keyframes.size());
  for (size_t i = 0; i < keyframes.size(); ++i) {
    const Quat& qq = keyframes[i].T_c_w.quat();
    q[i] = {qq.x(), qq.y(), qq.z(), qq.w()};
    const Vec3& tt = keyframes[i].T_c_w.translation();
    t[i] = {tt.x(), tt.y(), tt.z()};
  }
  auto write_back = [&] {
    for (size_t i = 0; i < keyframes.size(); ++i) {
      if (keyframes[i].fixed) continue;
      keyframes[i].T_c_w = SE3(Quat(q[i][3], q[i][0], q[i][1], q[i][2]), Vec3(t[i][0], t[i][1], t[i][2]));
    }
  };
  auto rms = [&] { return inlier_rms_px(keyframes, points, obs, result.outlier, k); };
  result.initial_rms_px = rms();

  AbortCallback callback(o.abort);
  const int passes = o.second_pass ? 2 : 1;
  for (int pass = 0; pass < passes; ++pass) {
    ceres::Problem::Options popt;
    popt.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(popt);
    ceres::EigenQuaternionManifold quat_manifold;
    std::vector<bool> point_used(points.size(), false);
    std::vector<bool> kf_used(keyframes.size(), false);
    for (size_t i = 0; i < obs.size(); ++i) {
      if (result.outlier[i]) continue;
      const auto& ob = obs[i];
      ceres::LossFunction* loss = pass == 0 ? new ceres::HuberLoss(o.huber_delta) : nullptr;
      problem.AddResidualBlock(ReprojectionError::create(ob.px.x(), ob.px.y(), std::sqrt(ob.inv_sigma2), k), loss,
                               q[ob.keyframe].data(), t[ob.keyframe].data(), points[ob.point].p_w.data());
      point_used[ob.point] = true;
      kf_used[ob.keyframe] = true;
    }
    for (size_t i = 0; i < keyframes.size(); ++i) {
      if (!kf_used[i]) continue;
      problem.SetManifold(q[i].data(), &quat_manifold);
      if (keyframes[i].fixed) {
        problem.SetParameterBlockConstant(q[i].data());
        problem.SetParameterBlockConstant(t[i].data());
      }
    }
    ceres::Solver::Options solver;
    solver.linear_solver_type = keyframes.size() > 60 && ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)
                                    ? ceres::SPARSE_SCHUR
                                    : ceres::DENSE_SCHUR;
    solver.max_num_iterations = pass == 0 ? o.iterations_first : o.iterations_second;
    solver.num_threads = o.threads;
    solver.logging_type = ceres::SILENT;
    if (o.abort) solver.callbacks.push_back(&callback);
    ceres::Solver::Summary summary;
    ceres::Solve(solver, &problem, &summary);
    if (o.abort && o.abort->load()) {
      result.aborted = true;
      break;
    }
    // Classify by the error after this pass.
    for (size_t i = 0; i < obs.size(); ++i) {
      bool behind;
      const BAKeyframe kf{SE3(Quat(q[obs[i].keyframe][3], q[obs[i].keyframe][0], q[obs[i].keyframe][1],
                                   q[obs[i].keyframe][2]),
                              Vec3(t[obs[i].keyframe][0], t[obs[i].keyframe][1], t[obs[i].keyframe][2])),
                          false};
      const double c = reprojection_chi2(kf, points[obs[i].point], obs[i], k, behind);
      result.outlier[i] = behind || c > o.chi2_threshold;
    }
  }
  write_back();
  result.n_outliers = 0;
  for (bool out : result.outlier) result.n_outliers += out;
  result.final_rms_px = rms();
  return result;
}

}  // namespace darkslam::optimize
