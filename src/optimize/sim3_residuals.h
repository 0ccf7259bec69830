// Similarity transforms for Ceres: parameters q (Eigen order x y z w, unit), t (3) and the
// logarithm of the scale (1), so that the scale stays positive without bounds.
#pragma once

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "common/sim3.h"

namespace darkslam::optimize {

template <typename T>
struct Sim3T {
  Eigen::Quaternion<T> q;
  Eigen::Matrix<T, 3, 1> t;
  T s;

  static Sim3T from(const T* q_xyzw, const T* t_xyz, const T* log_s) {
    using std::exp;  // ceres::exp for Jets by argument-dependent lookup
    return {Eigen::Quaternion<T>(q_xyzw[3], q_xyzw[0], q_xyzw[1], q_xyzw[2]),
            Eigen::Matrix<T, 3, 1>(t_xyz[0], t_xyz[1], t_xyz[2]), exp(log_s[0])};
  }
  static Sim3T constant(const Sim3& S) {
    return {S.quat().template cast<T>(), S.translation().template cast<T>(), T(S.scale())};
  }
  Sim3T inverse() const {
    const Eigen::Quaternion<T> qi = q.conjugate();
    return {qi, -(qi * t) / s, T(1.0) / s};
  }
  Sim3T operator*(const Sim3T& o) const { return {q * o.q, s * (q * o.t) + t, s * o.s}; }
  Eigen::Matrix<T, 3, 1> operator*(const Eigen::Matrix<T, 3, 1>& p) const { return s * (q * p) + t; }
};

// Storage of one similarity as Ceres parameter blocks.
struct Sim3Params {
  double q[4];
  double t[3];
  double log_s[1];

  explicit Sim3Params(const Sim3& S = Sim3())
      : q{S.quat().x(), S.quat().y(), S.quat().z(), S.quat().w()},
        t{S.translation().x(), S.translation().y(), S.translation().z()},
        log_s{std::log(S.scale())} {}
  Sim3 value() const { return Sim3(Quat(q[3], q[0], q[1], q[2]), Vec3(t[0], t[1], t[2]), std::exp(log_s[0])); }
};

}  // namespace darkslam::optimize
