// Reprojection residual of a map point in a pinhole camera (undistorted pixels), for Ceres.
// Parameters: q_c_w (Eigen quaternion order x y z w), t_c_w, p_w. The residual is whitened by
// the keypoint's scale-level sigma, so a squared residual is a chi-square value (2 dof).
#pragma once

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>
#include <ceres/sized_cost_function.h>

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

  // The analytic cost function (AnalyticReprojection, below): what bundle adjustment uses.
  static ceres::CostFunction* create(double u, double v, double inv_sigma, const PinholeIntrinsics& k);
  // The same residual differentiated by Ceres' automatic differentiation (the reference the
  // analytic Jacobians are tested against).
  static ceres::CostFunction* create_autodiff(double u, double v, double inv_sigma, const PinholeIntrinsics& k) {
    return new ceres::AutoDiffCostFunction<ReprojectionError, 2, 4, 3, 3>(new ReprojectionError(u, v, inv_sigma, k));
  }

 private:
  double u_, v_, inv_sigma_;
  PinholeIntrinsics k_;
};

// ReprojectionError with hand-derived Jacobians: the residual is the same expression (Ceres'
// UnitQuaternionRotatePoint, then the pinhole projection), and its derivatives with respect to
// the quaternion's four stored coefficients (x y z w; the manifold maps them to 3), the
// translation and the point are written out, which costs a fraction of the dual-number
// evaluation (see bench_optimize). point_fixed: the point is a constant (pose-only problems),
// and there are two parameter blocks.
class AnalyticReprojection : public ceres::CostFunction {
 public:
  AnalyticReprojection(double u, double v, double inv_sigma, const PinholeIntrinsics& k, const double* fixed_p_w)
      : u_(u), v_(v), inv_sigma_(inv_sigma), k_(k), fixed_(fixed_p_w != nullptr) {
    if (fixed_) p_fixed_[0] = fixed_p_w[0], p_fixed_[1] = fixed_p_w[1], p_fixed_[2] = fixed_p_w[2];
    set_num_residuals(2);
    mutable_parameter_block_sizes()->push_back(4);
    mutable_parameter_block_sizes()->push_back(3);
    if (!fixed_) mutable_parameter_block_sizes()->push_back(3);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const double* qe = parameters[0];  // x y z w
    const double x = qe[0], y = qe[1], z = qe[2], w = qe[3];
    const double* tc = parameters[1];
    const double* p = fixed_ ? p_fixed_ : parameters[2];
    // Rotation as UnitQuaternionRotatePoint computes it (unit norm assumed).
    const double R[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (w * y + x * z)},
                            {2 * (w * z + x * y), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                            {2 * (x * z - w * y), 2 * (w * x + y * z), 1 - 2 * (x * x + y * y)}};
    double pc[3];
    for (int r = 0; r < 3; ++r) pc[r] = R[r][0] * p[0] + R[r][1] * p[1] + R[r][2] * p[2] + tc[r];
    const double inv_z = 1.0 / pc[2];
    residuals[0] = (k_.fx * pc[0] * inv_z + k_.cx - u_) * inv_sigma_;
    residuals[1] = (k_.fy * pc[1] * inv_z + k_.cy - v_) * inv_sigma_;
    if (!jacobians) return true;
    // d residual / d p_c (2x3).
    const double su = inv_sigma_ * k_.fx * inv_z, sv = inv_sigma_ * k_.fy * inv_z;
    const double A[2][3] = {{su, 0, -su * pc[0] * inv_z}, {0, sv, -sv * pc[1] * inv_z}};
    if (jacobians[0]) {
      // d p_c / d (x y z w) (3x4).
      const double p0 = p[0], p1 = p[1], p2 = p[2];
      const double D[3][4] = {
          {2 * (y * p1 + z * p2), 2 * (-2 * y * p0 + x * p1 + w * p2), 2 * (-2 * z * p0 - w * p1 + x * p2),
           2 * (-z * p1 + y * p2)},
          {2 * (y * p0 - 2 * x * p1 - w * p2), 2 * (x * p0 + z * p2), 2 * (w * p0 - 2 * z * p1 + y * p2),
           2 * (z * p0 - x * p2)},
          {2 * (z * p0 + w * p1 - 2 * x * p2), 2 * (-w * p0 + z * p1 - 2 * y * p2), 2 * (x * p0 + y * p1),
           2 * (-y * p0 + x * p1)}};
      for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 4; ++c) jacobians[0][r * 4 + c] = A[r][0] * D[0][c] + A[r][1] * D[1][c] + A[r][2] * D[2][c];
    }
    if (jacobians[1]) {
      for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 3; ++c) jacobians[1][r * 3 + c] = A[r][c];
    }
    if (!fixed_ && jacobians[2]) {
      for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 3; ++c) jacobians[2][r * 3 + c] = A[r][0] * R[0][c] + A[r][1] * R[1][c] + A[r][2] * R[2][c];
    }
    return true;
  }

 private:
  double u_, v_, inv_sigma_;
  PinholeIntrinsics k_;
  bool fixed_;
  double p_fixed_[3] = {0, 0, 0};
};

inline ceres::CostFunction* ReprojectionError::create(double u, double v, double inv_sigma, const PinholeIntrinsics& k) {
  return new AnalyticReprojection(u, v, inv_sigma, k, nullptr);
}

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

  // Analytic (AnalyticReprojection with the point fixed).
  static ceres::CostFunction* create(double u, double v, double inv_sigma, const double* p_w,
                                     const PinholeIntrinsics& k) {
    return new AnalyticReprojection(u, v, inv_sigma, k, p_w);
  }
  static ceres::CostFunction* create_autodiff(double u, double v, double inv_sigma, const double* p_w,
                                              const PinholeIntrinsics& k) {
    return new ceres::AutoDiffCostFunction<PoseOnlyReprojectionError, 2, 4, 3>(
        new PoseOnlyReprojectionError(u, v, inv_sigma, p_w, k));
  }

 private:
  ReprojectionError full_;
  double p_w_[3];
};

}  // namespace darkslam::optimize
