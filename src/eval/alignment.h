// Aligning an estimated trajectory to ground truth: x_gt ≈ s·R·x_est + t.
//
// Positions: Umeyama, "Least-squares estimation of transformation parameters between two point
// patterns", PAMI 1991 (eqs. 38-42), computed as evo's umeyama_alignment does.
// Orientations (`RotationSource::Orientations`): R is the chordal L2 mean of R_gt_i·R_est_iᵀ,
// i.e. the projection of their sum onto SO(3) by SVD (Hartley et al., "Rotation averaging",
// IJCV 2013, sec. 5.1); then s and t minimize the position residuals for that fixed R. Use it
// when positions barely move (rotation-dominant sequences), where the rotation of a
// position-only fit is ill-conditioned.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "common/error.h"
#include "common/types.h"

namespace darkslam::eval {

enum class AlignMode { Sim3, Se3, Scale, None };
AlignMode parse_align_mode(const std::string& name);  // "sim3", "se3", "scale", "none"
std::string to_string(AlignMode mode);

enum class RotationSource { Positions, Orientations };
RotationSource parse_rotation_source(const std::string& name);  // "positions", "orientations"
std::string to_string(RotationSource source);

// Similarity transform S_gt_est: maps estimate coordinates into the ground-truth world.
struct Sim3 {
  Mat33 R = Mat33::Identity();
  Vec3 t = Vec3::Zero();
  double s = 1.0;

  Vec3 operator*(const Vec3& p_est) const { return s * (R * p_est) + t; }
  // A camera pose of the estimate in the ground-truth world. The rotation is R·R_est: the scale
  // belongs to positions only (OpenLORIS' evaluate.py turns s·R into a quaternion, which is only
  // valid for s = 1; that is not copied).
  SE3 apply(const SE3& T_w_c_est) const {
    return SE3(Quat(R) * T_w_c_est.quat(), *this * T_w_c_est.translation());
  }
};

struct AlignOptions {
  AlignMode mode = AlignMode::Sim3;
  RotationSource rotation = RotationSource::Positions;
  size_t first_n = 0;  // fit on the first n pairs only; 0: all pairs
};

// The best scale for the rotation from orientations is not positive: the estimate moved against
// the ground truth (a mirrored map). Carries that scale, so that a benchmark can class the run.
class NegativeScale : public Error {
 public:
  NegativeScale(const std::string& what, double scale) : Error(what), scale_(scale) {}
  double scale() const { return scale_; }

 private:
  double scale_;
};

// Fits S_gt_est on matched pairs (positions, and rotations for RotationSource::Orientations).
// Throws darkslam::Error for fewer than 3 pairs and for degenerate geometry (all points equal,
// collinear points for a rotation from positions, no spread for a scale; NegativeScale for a
// scale that is not positive with the rotation from orientations), never returns NaN.
// `scale` mode: only the scale of the Sim(3) fit is applied (as evo's --correct_scale alone).
Sim3 fit_alignment(const std::vector<Vec3>& p_est, const std::vector<Vec3>& p_gt,
                   const std::vector<Mat33>& R_est, const std::vector<Mat33>& R_gt,
                   const AlignOptions& options);

// Rotation angle of R in degrees, in [0, 180].
double rotation_angle_deg(const Mat33& R);

}  // namespace darkslam::eval
