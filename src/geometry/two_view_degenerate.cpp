// The two degenerate cases of two-view initialization: a pure rotation (no baseline: the
// rotation is all that can be known) and the two-fold decomposition of a plane's homography
// (two motions explain the matches equally; a third view chooses).
#include <fmt/format.h>

#include <Eigen/SVD>
#include <algorithm>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "geometry/opencv_pose.h"
#include "geometry/two_view.h"

namespace darkslam::geometry {

Mat33 rotation_from_bearings(const std::vector<Vec3>& b1, const std::vector<Vec3>& b2) {
  Mat33 M = Mat33::Zero();  // sum of b2 b1^T
  for (size_t i = 0; i < std::min(b1.size(), b2.size()); ++i) M += b2[i] * b1[i].transpose();
  if (b1.size() == 2) M += b2[0].cross(b2[1]).normalized() * b1[0].cross(b1[1]).normalized().transpose();
  Eigen::JacobiSVD<Mat33> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat33 D = Mat33::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

namespace {

struct Registration {
  SE3 T_c3_c1;
  std::vector<bool> inlier;  // per correspondence
  int n_inliers = 0;
  int n_seen = 0;  // good points the third view sees
};

// The candidate's points moved along their rays onto the least-squares plane through them. A
// short first baseline leaves each point's depth noisy (a few percent), too noisy to reproject
// into a third view within the noise; the plane, fitted to all of them, is not.
std::vector<Vec3> onto_plane(const MotionCandidate& c) {
  Vec3 mean = Vec3::Zero();
  int n = 0;
  for (size_t i = 0; i < c.good.size(); ++i)
    if (c.good[i]) mean += c.points_c1[i], ++n;
  std::vector<Vec3> out = c.points_c1;
  if (n < 3) return out;
  mean /= n;
  Mat33 C = Mat33::Zero();
  for (size_t i = 0; i < c.good.size(); ++i)
    if (c.good[i]) C += (c.points_c1[i] - mean) * (c.points_c1[i] - mean).transpose();
  const Vec3 normal = Eigen::JacobiSVD<Mat33>(C, Eigen::ComputeFullU).matrixU().col(2);
  const double d = normal.dot(mean);
  for (size_t i = 0; i < out.size(); ++i) {
    const double along = normal.dot(out[i]);
    if (std::fabs(along) > 1e-9 * out[i].norm()) out[i] *= d / along;
  }
  return out;
}

// PnP of one candidate's good points into the third view: EPnP in RANSAC, then Levenberg-
// Marquardt on the inliers; inliers are re-counted with the 2-dof chi-square gate.
Registration register_third_view(const MotionCandidate& c, const std::vector<std::optional<Vec2>>& px3,
                                 const Mat33& K, double sigma_px, bool planar) {
  Registration r;
  r.inlier.assign(px3.size(), false);
  const std::vector<Vec3> X = planar ? onto_plane(c) : c.points_c1;
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  std::vector<size_t> index;
  for (size_t i = 0; i < std::min(px3.size(), c.good.size()); ++i) {
    if (!c.good[i] || !px3[i]) continue;
    object.emplace_back(X[i].x(), X[i].y(), X[i].z());
    image.emplace_back(px3[i]->x(), px3[i]->y());
    index.push_back(i);
  }
  r.n_seen = static_cast<int>(object.size());
  if (object.size() < 6) return r;
  cv::Mat Kcv, rvec, tvec;
  cv::eigen2cv(K, Kcv);
  const double gate_px = std::sqrt(5.991) * sigma_px;
  std::vector<int> in;
  if (!cv::solvePnPRansac(object, image, Kcv, cv::noArray(), rvec, tvec, false, 200, static_cast<float>(gate_px),
                          0.999, in, cv::SOLVEPNP_EPNP) ||
      in.size() < 6) {
    return r;
  }
  std::vector<cv::Point3d> obj_in;
  std::vector<cv::Point2d> img_in;
  for (int k : in) obj_in.push_back(object[static_cast<size_t>(k)]), img_in.push_back(image[static_cast<size_t>(k)]);
  cv::solvePnP(obj_in, img_in, Kcv, cv::noArray(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE);
  r.T_c3_c1 = se3_from_rvec_tvec(rvec, tvec);
  const Mat33 R = r.T_c3_c1.rotation();
  const Vec3 t = r.T_c3_c1.translation();
  for (size_t k = 0; k < object.size(); ++k) {
    const Vec3 X3 = R * X[index[k]] + t;
    if (X3.z() <= 0) continue;
    const Vec2 u = (K * X3).hnormalized();
    if ((u - Vec2(image[k].x, image[k].y)).squaredNorm() > 5.991 * sigma_px * sigma_px) continue;
    r.inlier[index[k]] = true;
    ++r.n_inliers;
  }
  return r;
}

}  // namespace

ThirdViewResult resolve_with_third_view(const std::vector<MotionCandidate>& candidates,
                                        const std::vector<std::optional<Vec2>>& px3, const Mat33& K,
                                        bool planar, const TwoViewOptions& o) {
  ThirdViewResult res;
  if (candidates.size() < 2) {
    res.failure = "fewer than two candidates";
    return res;
  }
  std::vector<Registration> regs;
  for (const auto& c : candidates) {
    regs.push_back(register_third_view(c, px3, K, o.sigma_px, planar));
    res.inliers.push_back(regs.back().n_inliers);
  }
  size_t best = 0;
  for (size_t i = 1; i < regs.size(); ++i)
    if (regs[i].n_inliers > regs[best].n_inliers) best = i;
  int second = 0;
  for (size_t i = 0; i < regs.size(); ++i)
    if (i != best) second = std::max(second, regs[i].n_inliers);
  // The same bar as the two-view check: min_triangulated points, and the runner-up below the
  // homography's ambiguity ratio.
  if (regs[best].n_inliers < o.min_triangulated) {
    res.failure = fmt::format("third view: at most {} points register (need {})", regs[best].n_inliers,
                              o.min_triangulated);
    return res;
  }
  // The true structure explains the third view as the pair explained the second: at least
  // min_good_fraction of its points that view sees (a candidate that only partly fits is no
  // evidence either way).
  if (regs[best].n_inliers < o.min_good_fraction * regs[best].n_seen) {
    res.failure = fmt::format("third view: the best candidate explains {} of the {} points it sees (need {:.0f}%)",
                              regs[best].n_inliers, regs[best].n_seen, 100 * o.min_good_fraction);
    return res;
  }
  if (second > 0.75 * regs[best].n_inliers) {
    res.failure = fmt::format("third view: still ambiguous ({} and {} points register)", regs[best].n_inliers, second);
    return res;
  }
  res.ok = true;
  res.best = static_cast<int>(best);
  res.T_c3_c1 = regs[best].T_c3_c1;
  res.inlier = std::move(regs[best].inlier);
  return res;
}

}  // namespace darkslam::geometry
