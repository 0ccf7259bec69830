#include "geometry/sim3_solver.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>

namespace darkslam::geometry {

namespace {

// Spread of a point set: the second largest eigenvalue of its scatter over the largest (0 for
// coincident or collinear points, for which the rotation is undetermined).
double planarity(const std::vector<Vec3>& p) {
  Vec3 mean = Vec3::Zero();
  for (const Vec3& x : p) mean += x;
  mean /= static_cast<double>(p.size());
  Mat33 scatter = Mat33::Zero();
  for (const Vec3& x : p) scatter += (x - mean) * (x - mean).transpose();
  const Vec3 ev = Eigen::SelfAdjointEigenSolver<Mat33>(scatter, Eigen::EigenvaluesOnly).eigenvalues();  // ascending
  return ev(2) > 0 ? ev(1) / ev(2) : 0.0;
}

bool in_front_within(const Vec3& p_c, const Vec2& px, double max_err2, const Mat33& K) {
  if (p_c.z() <= 0) return false;
  const Vec2 uv(K(0, 0) * p_c.x() / p_c.z() + K(0, 2), K(1, 1) * p_c.y() / p_c.z() + K(1, 2));
  return (uv - px).squaredNorm() < max_err2;
}

}  // namespace

bool align_sim3(const std::vector<Vec3>& p1, const std::vector<Vec3>& p2, Sim3& S_1_2) {
  if (p1.size() != p2.size() || p1.size() < 3) return false;
  if (planarity(p1) < 1e-10 || planarity(p2) < 1e-10) return false;
  Eigen::Matrix3Xd src(3, static_cast<Eigen::Index>(p2.size())), dst(3, static_cast<Eigen::Index>(p1.size()));
  for (size_t i = 0; i < p1.size(); ++i) {
    src.col(static_cast<Eigen::Index>(i)) = p2[i];
    dst.col(static_cast<Eigen::Index>(i)) = p1[i];
  }
  const Mat44 T = Eigen::umeyama(src, dst, true);  // dst ≈ T * src
  const Mat33 sR = T.topLeftCorner<3, 3>();
  const double s = std::cbrt(sR.determinant());
  if (!std::isfinite(s) || s <= 0) return false;
  S_1_2 = Sim3(Mat33(sR / s), Vec3(T.topRightCorner<3, 1>()), s);
  return true;
}

bool sim3_inlier(const Sim3Correspondence& c, const Sim3& S_1_2, const Sim3& S_2_1, const Mat33& K) {
  return in_front_within(S_1_2 * c.p2_c, c.px1, c.max_err2_1, K) && in_front_within(S_2_1 * c.p1_c, c.px2, c.max_err2_2, K);
}

Sim3RansacResult ransac_sim3(const std::vector<Sim3Correspondence>& corr, const Mat33& K,
                             const Sim3RansacOptions& o) {
  Sim3RansacResult best;
  const size_t n = corr.size();
  best.inlier.assign(n, false);
  if (n < 3 || static_cast<int>(n) < o.min_inliers) return best;

  auto score = [&](const Sim3& S, std::vector<bool>& inlier) {
    const Sim3 S_2_1 = S.inverse();
    int count = 0;
    for (size_t i = 0; i < n; ++i) count += (inlier[i] = sim3_inlier(corr[i], S, S_2_1, K));
    return count;
  };

  std::mt19937_64 rng(o.seed);
  std::uniform_int_distribution<size_t> pick(0, n - 1);
  std::vector<bool> inlier(n);
  std::vector<Vec3> s1(3), s2(3);
  // Iterations needed for `probability` of one clean sample at the current inlier ratio
  // (Hartley & Zisserman, eq. 4.18), at most max_iterations.
  int needed = o.max_iterations;
  for (int it = 0; it < needed; ++it) {
    best.iterations = it + 1;
    size_t idx[3];
    idx[0] = pick(rng);
    do idx[1] = pick(rng);
    while (idx[1] == idx[0]);
    do idx[2] = pick(rng);
    while (idx[2] == idx[0] || idx[2] == idx[1]);
    for (int k = 0; k < 3; ++k) s1[static_cast<size_t>(k)] = corr[idx[k]].p1_c, s2[static_cast<size_t>(k)] = corr[idx[k]].p2_c;
    Sim3 S;
    if (!align_sim3(s1, s2, S)) continue;
    const int count = score(S, inlier);
    if (count > best.n_inliers) {
      best.n_inliers = count;
      best.S_1_2 = S;
      best.inlier = inlier;
      const double w = static_cast<double>(count) / static_cast<double>(n);
      const double denom = std::log(1.0 - w * w * w);
      if (w >= 1.0) {
        needed = it + 1;
      } else if (denom < 0) {
        needed = std::min(o.max_iterations, static_cast<int>(std::ceil(std::log(1.0 - o.probability) / denom)));
      }
    }
  }
  if (best.n_inliers >= 3) {
    // Refit on every inlier: the minimal sample carries its points' noise.
    std::vector<Vec3> q1, q2;
    for (size_t i = 0; i < n; ++i) {
      if (best.inlier[i]) q1.push_back(corr[i].p1_c), q2.push_back(corr[i].p2_c);
    }
    Sim3 S;
    if (align_sim3(q1, q2, S)) {
      const int count = score(S, inlier);
      if (count >= best.n_inliers) best.n_inliers = count, best.S_1_2 = S, best.inlier = inlier;
    }
  }
  best.ok = best.n_inliers >= o.min_inliers;
  return best;
}

}  // namespace darkslam::geometry
