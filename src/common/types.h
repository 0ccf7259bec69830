// Eigen aliases and the rigid transform used everywhere (one header, as stella_vslam's type.h).
//
// Naming: T_a_b maps points from frame b to frame a (p_a = T_a_b * p_b).
// T_w_c is a camera pose in the world; T_c_w its inverse.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace darkslam {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;
using Mat22 = Eigen::Matrix2d;
using Mat33 = Eigen::Matrix3d;
using Mat34 = Eigen::Matrix<double, 3, 4>;
using Mat44 = Eigen::Matrix4d;
using Quat = Eigen::Quaterniond;

// Rigid-body transform: rotation as a unit quaternion plus a translation.
class SE3 {
 public:
  SE3() : q_(Quat::Identity()), t_(Vec3::Zero()) {}
  SE3(const Quat& q, const Vec3& t) : q_(q.normalized()), t_(t) {}
  SE3(const Mat33& R, const Vec3& t) : q_(Quat(R).normalized()), t_(t) {}

  static SE3 identity() { return SE3(); }
  // From the top 3x4 block of a homogeneous matrix (rotation block re-orthonormalized).
  static SE3 from_matrix(const Mat34& m);

  const Quat& quat() const { return q_; }
  Mat33 rotation() const { return q_.toRotationMatrix(); }
  const Vec3& translation() const { return t_; }
  Mat34 matrix3x4() const;
  Mat44 matrix() const;

  SE3 inverse() const {
    const Quat qi = q_.conjugate();
    return SE3(qi, -(qi * t_));
  }
  SE3 operator*(const SE3& other) const { return SE3(q_ * other.q_, q_ * other.t_ + t_); }
  Vec3 operator*(const Vec3& p) const { return q_ * p + t_; }

 private:
  Quat q_;
  Vec3 t_;
};

}  // namespace darkslam
