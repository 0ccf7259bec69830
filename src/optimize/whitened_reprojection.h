// The whitened reprojection residual of a point in a pinhole camera (ReprojectionError's
// expression) with its Jacobians in the tangent space of Ceres' quaternion manifold, for the
// solvers that do not go through Ceres (schur_bundle_adjuster.cpp, pose_optimizer.cpp).
#pragma once

#include <cmath>

#include "common/types.h"
#include "optimize/reprojection_error.h"

namespace darkslam::optimize {

struct WhitenedResidual {
  Vec2 r;
  Eigen::Matrix<double, 2, 6> J_pose;  // d rotation (Ceres' quaternion delta), d translation
  Eigen::Matrix<double, 2, 3> J_point;
};

inline Mat33 skew(const Vec3& v) {
  Mat33 m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

// R_c_w, t_c_w: the camera's pose; px: the undistorted keypoint; inv_sigma2: 1 / sigma^2 of its
// level. False when the point is on the camera's plane or a value is not finite.
inline bool whitened_residual(const Mat33& R_c_w, const Vec3& t_c_w, const Vec3& p_w, const Vec2& px, double inv_sigma2,
                              const PinholeIntrinsics& k, bool jacobians, WhitenedResidual& out) {
  const Vec3 Rp = R_c_w * p_w;
  const Vec3 pc = Rp + t_c_w;
  if (!(std::abs(pc.z()) > 1e-12)) return false;
  const double inv_z = 1.0 / pc.z(), inv_sigma = std::sqrt(inv_sigma2);
  out.r = Vec2((k.fx * pc.x() * inv_z + k.cx - px.x()) * inv_sigma, (k.fy * pc.y() * inv_z + k.cy - px.y()) * inv_sigma);
  if (!jacobians) return std::isfinite(out.r.x()) && std::isfinite(out.r.y());
  const double su = inv_sigma * k.fx * inv_z, sv = inv_sigma * k.fy * inv_z;
  Eigen::Matrix<double, 2, 3> A;
  A << su, 0, -su * pc.x() * inv_z, 0, sv, -sv * pc.y() * inv_z;
  out.J_pose.leftCols<3>() = A * (-2.0 * skew(Rp));  // d(Exp(2d) R p)/dd at 0
  out.J_pose.rightCols<3>() = A;
  out.J_point = A * R_c_w;
  return std::isfinite(out.r.x()) && std::isfinite(out.r.y());
}

}  // namespace darkslam::optimize
