// Similarity transform (rotation, translation, positive scale), the pose type of monocular loop
// closing, whose drift includes the scale (Strasdat et al., "Scale drift-aware large scale
// monocular SLAM", RSS 2010).
//
// Naming as SE3: S_a_b maps points from frame b to frame a, p_a = s * R * p_b + t.
#pragma once

#include "common/types.h"

namespace darkslam {

class Sim3 {
 public:
  Sim3() : q_(Quat::Identity()), t_(Vec3::Zero()) {}
  Sim3(const Quat& q, const Vec3& t, double s) : q_(q.normalized()), t_(t), s_(s) {}
  Sim3(const Mat33& R, const Vec3& t, double s) : q_(Quat(R).normalized()), t_(t), s_(s) {}
  // A rigid transform as a similarity of scale 1.
  explicit Sim3(const SE3& T) : q_(T.quat()), t_(T.translation()) {}

  const Quat& quat() const { return q_; }
  Mat33 rotation() const { return q_.toRotationMatrix(); }
  const Vec3& translation() const { return t_; }
  double scale() const { return s_; }

  Sim3 inverse() const {
    const Quat qi = q_.conjugate();
    return Sim3(qi, -(qi * t_) / s_, 1.0 / s_);
  }
  Sim3 operator*(const Sim3& o) const { return Sim3(q_ * o.q_, s_ * (q_ * o.t_) + t_, s_ * o.s_); }
  Vec3 operator*(const Vec3& p) const { return s_ * (q_ * p) + t_; }

  // For a corrected camera pose S_c_w: the rigid pose of the same camera once the world is
  // expressed at this pose's scale, [R, t / s] (p_c / s = R p_w + t / s). ORB-SLAM2 converts
  // its corrected Sim(3) poses back to keyframe poses this way.
  SE3 to_se3() const { return SE3(q_, t_ / s_); }

 private:
  Quat q_;
  Vec3 t_;
  double s_ = 1.0;
};

}  // namespace darkslam
