// The pieces of Ceres' Levenberg-Marquardt that our own solvers (schur_bundle_adjuster.cpp,
// pose_optimizer.cpp) reproduce, so that they take the steps Ceres takes on the same problem:
// the trust region and its update, the Jacobi-scaled LM diagonal, the stopping tolerances,
// the quaternion manifold's plus and the Huber loss with its corrector's weight.
#pragma once

#include <algorithm>
#include <cmath>

#include "common/types.h"

namespace darkslam::optimize::lm {

// Ceres' trust-region and stopping constants (Solver::Options defaults).
constexpr double kInitialRadius = 1e4, kMaxRadius = 1e16, kMinRadius = 1e-32;
constexpr double kMinDiagonal = 1e-6, kMaxDiagonal = 1e32;
constexpr double kMinRelativeDecrease = 1e-3, kFunctionTolerance = 1e-6, kParameterTolerance = 1e-8;

// Ceres' EigenQuaternionManifold::Plus: [cos|d|, sin|d| d/|d|] * q (a rotation by 2|d|).
inline Quat quat_plus(const Quat& q, const Vec3& d) {
  const double n = d.norm();
  if (n == 0) return q;
  const double s = std::sin(n) / n;
  return Quat(std::cos(n), s * d.x(), s * d.y(), s * d.z()) * q;
}

// Ceres' HuberLoss(a) on s = |r|^2: rho(s) and the weight rho'(s) its corrector applies.
inline void huber(double s, double a, bool robust, double& rho, double& weight) {
  if (!robust || s <= a * a) {
    rho = s, weight = 1.0;
    return;
  }
  const double root = std::sqrt(s);
  rho = 2 * a * root - a * a;
  weight = a / root;
}

// Ceres' Jacobi scaling of a column whose J^T J diagonal is h (from the first linearization).
inline double jacobi_scale(double h) { return 1.0 / (1.0 + std::sqrt(h)); }

// Ceres' LM diagonal: the diagonal of J^T J in scaled columns, clamped, expressed back in the
// unscaled variables.
inline double lm_diagonal(double h, double scale) {
  return std::clamp(h * scale * scale, kMinDiagonal, kMaxDiagonal) / (scale * scale);
}

// The radius and its update: a step of quality q (actual over predicted decrease) above
// kMinRelativeDecrease is taken and widens the radius; otherwise the radius shrinks by a
// factor that doubles with each refusal in a row.
class TrustRegion {
 public:
  double lambda() const { return 1.0 / radius_; }
  static bool accepts(double quality) { return quality > kMinRelativeDecrease; }
  void accepted(double quality) {
    radius_ = std::min(kMaxRadius, radius_ / std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * quality - 1.0, 3)));
    decrease_factor_ = 2.0;
  }
  // False once the radius is below Ceres' minimum: the solve ends.
  bool refused() {
    radius_ /= decrease_factor_;
    decrease_factor_ *= 2.0;
    return radius_ >= kMinRadius;
  }

 private:
  double radius_ = kInitialRadius, decrease_factor_ = 2.0;
};

// Ceres' parameter tolerance: the step is small against the parameters' norm (x2: their
// squared norm, quaternions by their four coefficients).
inline bool step_is_negligible(double step2, double x2) {
  return std::sqrt(step2) <= kParameterTolerance * (std::sqrt(x2) + kParameterTolerance);
}

// Ceres' function tolerance: a candidate that changes the cost by at most this share ends the
// solve, and is not taken.
inline bool cost_change_is_negligible(double cost, double new_cost) {
  return std::abs(cost - new_cost) <= kFunctionTolerance * cost;
}

}  // namespace darkslam::optimize::lm
