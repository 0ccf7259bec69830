#include "eval/alignment.h"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace darkslam::eval {

AlignMode parse_align_mode(const std::string& name) {
  if (name == "sim3") return AlignMode::Sim3;
  if (name == "se3") return AlignMode::Se3;
  if (name == "scale") return AlignMode::Scale;
  if (name == "none") return AlignMode::None;
  fail("unknown alignment '{}' (expected sim3, se3, scale or none)", name);
}

std::string to_string(AlignMode mode) {
  switch (mode) {
    case AlignMode::Sim3: return "sim3";
    case AlignMode::Se3: return "se3";
    case AlignMode::Scale: return "scale";
    case AlignMode::None: return "none";
  }
  return "?";
}

RotationSource parse_rotation_source(const std::string& name) {
  if (name == "positions") return RotationSource::Positions;
  if (name == "orientations") return RotationSource::Orientations;
  fail("unknown rotation source '{}' (expected positions or orientations)", name);
}

std::string to_string(RotationSource source) {
  return source == RotationSource::Positions ? "positions" : "orientations";
}

namespace {

// Projection onto SO(3): U·diag(1, 1, det(U·Vᵀ))·Vᵀ of M = U·D·Vᵀ.
Mat33 project_to_rotation(const Eigen::JacobiSVD<Mat33>& svd, Mat33* sign = nullptr) {
  Mat33 S = Mat33::Identity();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) S(2, 2) = -1.0;
  if (sign) *sign = S;
  return svd.matrixU() * S * svd.matrixV().transpose();
}

}  // namespace

Sim3 fit_alignment(const std::vector<Vec3>& p_est_all, const std::vector<Vec3>& p_gt_all,
                   const std::vector<Mat33>& R_est_all, const std::vector<Mat33>& R_gt_all,
                   const AlignOptions& options) {
  if (p_est_all.size() != p_gt_all.size()) fail("alignment: {} estimated but {} ground-truth positions", p_est_all.size(), p_gt_all.size());
  const size_t n = options.first_n > 0 ? std::min(options.first_n, p_est_all.size()) : p_est_all.size();
  if (n < 3) {
    fail("alignment needs at least 3 matched poses, got {}{}", n,
         options.first_n > 0 ? fmt::format(" (fit on the first {})", options.first_n) : std::string());
  }
  Sim3 S;
  if (options.mode == AlignMode::None) return S;

  const bool from_orientations = options.rotation == RotationSource::Orientations;
  if (from_orientations && (R_est_all.size() < n || R_gt_all.size() < n)) {
    fail("alignment: rotation from orientations needs the orientations of every pair");
  }
  if (from_orientations && options.mode == AlignMode::Scale) {
    fail("alignment: 'scale' fits no rotation, so a rotation from orientations does not apply "
         "(use sim3 or se3)");
  }

  const double nd = static_cast<double>(n);
  Vec3 mean_est = Vec3::Zero(), mean_gt = Vec3::Zero();
  for (size_t i = 0; i < n; ++i) {
    mean_est += p_est_all[i];
    mean_gt += p_gt_all[i];
  }
  mean_est /= nd;
  mean_gt /= nd;
  double var_est = 0.0;  // sigma_x^2 of Umeyama eq. 36
  Mat33 cov = Mat33::Zero();  // Sigma_xy of eq. 38 (gt x est)
  for (size_t i = 0; i < n; ++i) {
    const Vec3 de = p_est_all[i] - mean_est;
    var_est += de.squaredNorm();
    cov += (p_gt_all[i] - mean_gt) * de.transpose();
  }
  var_est /= nd;
  cov /= nd;

  const bool needs_scale = options.mode == AlignMode::Sim3 || options.mode == AlignMode::Scale;
  // Spread small against the points' magnitude means they coincide up to rounding.
  const double magnitude = std::max(1.0, mean_est.squaredNorm());
  if (needs_scale && !(var_est > 1e-20 * magnitude)) {
    fail("alignment is degenerate: the {} matched estimated positions all coincide, so no scale "
         "can be fitted", n);
  }

  if (!from_orientations) {
    const Eigen::JacobiSVD<Mat33> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Vec3 d = svd.singularValues();
    // Rank >= 2 is needed for a unique rotation (evo raises "Degenerate covariance rank").
    const bool rotation_needed = options.mode != AlignMode::Scale;
    if (!(d(0) > 0.0) || (rotation_needed && !(d(1) > 1e-10 * d(0)))) {
      fail("alignment is degenerate: the {} matched positions are {} (covariance singular values "
           "{:.3g} {:.3g} {:.3g}), so the alignment is not determined; try --rot-from "
           "orientations or --align none", n, d(0) > 0.0 ? "collinear" : "all at one point", d(0), d(1), d(2));
    }
    Mat33 sign;
    const Mat33 R = project_to_rotation(svd, &sign);
    const double s = needs_scale ? (svd.singularValues().asDiagonal() * sign).trace() / var_est : 1.0;
    if (options.mode == AlignMode::Scale) {
      S.s = s;
      return S;
    }
    S.R = R;
    S.s = s;
  } else {
    Mat33 sum = Mat33::Zero();
    for (size_t i = 0; i < n; ++i) sum += R_gt_all[i] * R_est_all[i].transpose();
    const Eigen::JacobiSVD<Mat33> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
    S.R = project_to_rotation(svd);
    if (needs_scale) {
      // argmin_s sum |(g_i - g) - s R (e_i - e)|^2 = sum (g_i - g)ᵀ R (e_i - e) / sum |e_i - e|^2.
      S.s = (cov * S.R.transpose()).trace() / var_est;
      if (!(S.s > 0.0)) {
        throw NegativeScale(fmt::format("alignment is degenerate: with the rotation from orientations the best "
                                        "scale is {:.3g} (estimated and ground-truth motion do not agree in "
                                        "direction)", S.s),
                            S.s);
      }
    }
  }
  S.t = mean_gt - S.s * (S.R * mean_est);
  return S;
}

double rotation_angle_deg(const Mat33& R) {
  // acos is poorly conditioned near 0 and 180 degrees; the angle of the quaternion is not.
  const Eigen::AngleAxisd aa(Quat(R).normalized());
  double angle = aa.angle();
  if (angle > M_PI) angle = 2.0 * M_PI - angle;
  return angle * 180.0 / M_PI;
}

}  // namespace darkslam::eval
