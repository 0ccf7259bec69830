// Reprojection residual of a map point in a pinhole camera (undistorted pixels), for Ceres.
// Parameters: q_c_w (Eigen quaternion order x y z w), t_c_w, p_w. The residual is whitened by
// the keypoint's scale-level sigma, so a squared residual is a chi-square value (2 dof).
#pragma once

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>

namespace darkslam::optimize {

struct PinholeIntrinsics {
  double fx = 1, fy = 1, cx = 0, cy = 0;
};

class ReprojectionError {
 public:
  ReprojectionError(double u, double v, double inv_sigma, const PinholeIntrinsics& k)
      : u_(u), v_(v), inv_sigma_(inv_sigma), k_(k) {}

  template <typename T>
  bool operator()(const T* q_c_w, const T* t_c_w, const T* p_w, T* residual) const {
    // Ceres' rotation helpers take w x y z; Eigen stores x y z w.
    const T q[4] = {q_c_w[3], q_c_w[0], q_c_w[1], q_c_w[2]};
    T p_c[3];
    ceres::UnitQuaternionRotatePoint(q, p_w, p_c);
    p_c[0] += t_c_w[0];
    p_c[1] += t_c_w[1];
    p_c[2] += t_c_w[2];
    const T inv_z = T(1.0) / p_c[2];
    residual[0] = (T(k_.fx) * p_c[0] * inv_z + T(k_.cx) - T(u_)) * T(inv_sigma_);
    residual[1] = (T(k_.fy) * p_c[1] * inv_z + T(k_.cy) - T(v_)) * T(inv_sigma_);
    return true;
  }

  static ceres::CostFunction* create(double u, double v, double inv_sigma, const PinholeIntrinsics& k) {
    return new ceres::AutoDiffCostFunction<ReprojectionError, 2, 4, 3, 3>(new ReprojectionError(u, v, inv_sigma, k));
  }

 private:
  double u_, v_, inv_sigma_;
  PinholeIntrinsics k_;
};

// The same residual with the point held fixed (pose-only optimization).
class PoseOnlyReprojectionError {
 public:
  PoseOnlyReprojectionError(double u, double v, double inv_sigma, const double* p_w, const PinholeIntrinsics& k)
      : full_(u, v, inv_sigma, k), p_w_{p_w[0], p_w[1], p_w[2]} {}

  template <typename T>
  bool operator()(const T* q_c_w, const T* t_c_w, T* residual) const {
    const T p[3] = {T(p_w_[0]), T(p_w_[1]), T(p_w_[2])};
    return full_(q_c_w, t_c_w, p, residual);
  }

  static ceres::CostFunction* create(double u, double v, double inv_sigma, const double* p_w,
                                     const PinholeIntrinsics& k) {
    return new ceres::AutoDiffCostFunction<PoseOnlyReprojectionError, 2, 4, 3>(
        new PoseOnlyReprojectionError(u, v, inv_sigma, p_w, k));
  }

 private:
  ReprojectionError full_;
  double p_w_[3];
};

}  // namespace darkslam::optimize
