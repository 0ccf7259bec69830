#include "geometry/two_view.h"

#include <fmt/format.h>
#include <tbb/parallel_invoke.h>

#include <Eigen/SVD>
#include <algorithm>
#include <functional>
#include <cmath>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <random>

#include "geometry/triangulation.h"

namespace darkslam::geometry {

namespace {

// Hartley normalization: centroid at the origin, mean distance sqrt(2).
Mat33 normalize(const std::vector<Vec2>& p, std::vector<Vec2>& out) {
  Vec2 mean = Vec2::Zero();
  for (const auto& x : p) mean += x;
  mean /= static_cast<double>(p.size());
  double dist = 0;
  for (const auto& x : p) dist += (x - mean).norm();
  dist /= static_cast<double>(p.size());
  const double s = dist > 1e-12 ? std::sqrt(2.0) / dist : 1.0;
  out.resize(p.size());
  for (size_t i = 0; i < p.size(); ++i) out[i] = (p[i] - mean) * s;
  Mat33 T;
  T << s, 0, -s * mean.x(), 0, s, -s * mean.y(), 0, 0, 1;
  return T;
}

Eigen::Matrix<double, 9, 1> null_vector(const Eigen::MatrixXd& A) {
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  return svd.matrixV().col(8);
}

struct Scored {
  Mat33 M = Mat33::Identity();
  double score = 0.0;
  std::vector<bool> inliers;
};

// ORB-SLAM's gates: chi-square at 95% for 2 dof (5.991) for the homography's point transfer,
// 1 dof (3.841) for the distance to an epipolar line; every inlier scores (5.991 - d^2/sigma^2).
constexpr double kChi2Two = 5.991;
constexpr double kChi2One = 3.841;

double score_homography(const Mat33& H, const std::vector<Vec2>& p1, const std::vector<Vec2>& p2, double sigma,
                        std::vector<bool>& inliers) {
  const Mat33 Hinv = H.inverse();
  const double inv_s2 = 1.0 / (sigma * sigma);
  double score = 0;
  inliers.assign(p1.size(), false);
  for (size_t i = 0; i < p1.size(); ++i) {
    bool in = true;
    const Vec3 a = H * p1[i].homogeneous();
    const double e2 = (a.hnormalized() - p2[i]).squaredNorm() * inv_s2;
    if (!(e2 <= kChi2Two)) in = false; else score += kChi2Two - e2;
    const Vec3 b = Hinv * p2[i].homogeneous();
    const double e1 = (b.hnormalized() - p1[i]).squaredNorm() * inv_s2;
    if (!(e1 <= kChi2Two)) in = false; else score += kChi2Two - e1;
    inliers[i] = in;
  }
  return score;
}

double score_fundamental(const Mat33& F, const std::vector<Vec2>& p1, const std::vector<Vec2>& p2, double sigma,
                         std::vector<bool>& inliers) {
  const double inv_s2 = 1.0 / (sigma * sigma);
  double score = 0;
  inliers.assign(p1.size(), false);
  for (size_t i = 0; i < p1.size(); ++i) {
    bool in = true;
    const Vec3 x1 = p1[i].homogeneous(), x2 = p2[i].homogeneous();
    const Vec3 l2 = F * x1;  // epipolar line in image 2
    const double d2 = x2.dot(l2);
    const double e2 = d2 * d2 / (l2.x() * l2.x() + l2.y() * l2.y()) * inv_s2;
    if (!(e2 <= kChi2One)) in = false; else score += kChi2Two - e2;
    const Vec3 l1 = F.transpose() * x2;
    const double d1 = x1.dot(l1);
    const double e1 = d1 * d1 / (l1.x() * l1.x() + l1.y() * l1.y()) * inv_s2;
    if (!(e1 <= kChi2One)) in = false; else score += kChi2Two - e1;
    inliers[i] = in;
  }
  return score;
}

struct Hypothesis {
  Mat33 R;
  Vec3 t;
};

struct CheckResult {
  int n_good = 0;
  double parallax_deg = 0;
  std::vector<Vec3> points;
  std::vector<bool> good;
};

// Triangulates the inliers for one motion hypothesis and counts the points that are in front of
// both cameras and reproject within o.check_error_sigmas sigmas (2: squared error below 4 sigma^2,
// as ORB-SLAM).
CheckResult check_motion(const Hypothesis& h, const std::vector<Vec2>& p1, const std::vector<Vec2>& p2,
                         const std::vector<bool>& inliers, const Mat33& K, const TwoViewOptions& o) {
  const double sigma = o.sigma_px, infinite_cos = o.infinite_parallax_cos;
  const int parallax_rank = o.min_triangulated;
  CheckResult r;
  r.points.assign(p1.size(), Vec3::Zero());
  r.good.assign(p1.size(), false);
  Mat34 P1 = Mat34::Zero();
  P1.leftCols<3>() = K;
  Mat34 Rt;
  Rt.leftCols<3>() = h.R;
  Rt.col(3) = h.t;
  const Mat34 P2 = K * Rt;
  const Vec3 O1 = Vec3::Zero();
  const Vec3 O2 = -h.R.transpose() * h.t;
  const double th2 = o.check_error_sigmas * o.check_error_sigmas * sigma * sigma;
  std::vector<double> parallaxes;
  for (size_t i = 0; i < p1.size(); ++i) {
    if (!inliers[i]) continue;
    Vec3 X;
    if (!triangulate_dlt(P1, P2, p1[i], p2[i], X)) continue;
    const double par = parallax_rad(X, O1, O2);
    const double cos_par = std::cos(par);
    const Vec3 X2 = h.R * X + h.t;
    // Points at (near) infinity have no reliable depth sign: only reject negative depth with parallax.
    if (X.z() <= 0 && cos_par < infinite_cos) continue;
    if (X2.z() <= 0 && cos_par < infinite_cos) continue;
    const Vec2 u1 = (K * X).hnormalized();
    const Vec2 u2 = (K * X2).hnormalized();
    if ((u1 - p1[i]).squaredNorm() > th2 || (u2 - p2[i]).squaredNorm() > th2) continue;
    ++r.n_good;
    parallaxes.push_back(par);
    r.points[i] = X;
    r.good[i] = cos_par < infinite_cos;
  }
  if (!parallaxes.empty()) {
    // The parallax that the parallax_rank-th best point reaches (the least of all with fewer).
    std::sort(parallaxes.begin(), parallaxes.end(), std::greater<>());
    const size_t k = std::min(parallaxes.size(), static_cast<size_t>(std::max(1, parallax_rank))) - 1;
    r.parallax_deg = parallaxes[k] * 180.0 / M_PI;
  }
  return r;
}

std::vector<Hypothesis> hypotheses_from_fundamental(const Mat33& F, const Mat33& K) {
  const Mat33 E = K.transpose() * F * K;
  Eigen::JacobiSVD<Mat33> svd(E, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat33 U = svd.matrixU(), V = svd.matrixV();
  Mat33 W;
  W << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  Mat33 R1 = U * W * V.transpose();
  if (R1.determinant() < 0) R1 = -R1;
  Mat33 R2 = U * W.transpose() * V.transpose();
  if (R2.determinant() < 0) R2 = -R2;
  const Vec3 t = U.col(2).normalized();
  return {{R1, t}, {R1, -t}, {R2, t}, {R2, -t}};
}

std::vector<Hypothesis> hypotheses_from_homography(const Mat33& H, const Mat33& K) {
  cv::Mat Hcv, Kcv;
  cv::eigen2cv(H, Hcv);
  cv::eigen2cv(K, Kcv);
  std::vector<cv::Mat> Rs, ts, ns;
  cv::decomposeHomographyMat(Hcv, Kcv, Rs, ts, ns);
  std::vector<Hypothesis> out;
  for (size_t i = 0; i < Rs.size(); ++i) {
    Mat33 R;
    Vec3 t;
    cv::cv2eigen(Rs[i], R);
    cv::cv2eigen(ts[i], t);
    if (t.norm() < 1e-9) continue;  // pure rotation: no baseline to triangulate with
    out.push_back({R, t.normalized()});
  }
  return out;
}

}  // namespace

Mat33 homography_dlt(const std::vector<Vec2>& p1, const std::vector<Vec2>& p2) {
  std::vector<Vec2> n1, n2;
  const Mat33 T1 = normalize(p1, n1), T2 = normalize(p2, n2);
  Eigen::MatrixXd A(2 * p1.size(), 9);
  for (size_t i = 0; i < p1.size(); ++i) {
    const double u1 = n1[i].x(), v1 = n1[i].y(), u2 = n2[i].x(), v2 = n2[i].y();
    A.row(2 * i) << 0, 0, 0, -u1, -v1, -1, v2 * u1, v2 * v1, v2;
    A.row(2 * i + 1) << u1, v1, 1, 0, 0, 0, -u2 * u1, -u2 * v1, -u2;
  }
  const auto h = null_vector(A);
  Mat33 Hn;
  Hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  return T2.inverse() * Hn * T1;
}

Mat33 fundamental_8point(const std::vector<Vec2>& p1, const std::vector<Vec2>& p2) {
  std::vector<Vec2> n1, n2;
  const Mat33 T1 = normalize(p1, n1), T2 = normalize(p2, n2);
  Eigen::MatrixXd A(p1.size(), 9);
  for (size_t i = 0; i < p1.size(); ++i) {
    const double u1 = n1[i].x(), v1 = n1[i].y(), u2 = n2[i].x(), v2 = n2[i].y();
    A.row(i) << u2 * u1, u2 * v1, u2, v2 * u1, v2 * v1, v2, u1, v1, 1;
  }
  if (A.rows() < 9) A.conservativeResize(9, Eigen::NoChange), A.row(8).setZero();
  const auto f = null_vector(A);
  Mat33 Fn;
  Fn << f(0), f(1), f(2), f(3), f(4), f(5), f(6), f(7), f(8);
  Eigen::JacobiSVD<Mat33> svd(Fn, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Vec3 s = svd.singularValues();
  s(2) = 0;
  Fn = svd.matrixU() * s.asDiagonal() * svd.matrixV().transpose();
  return T2.transpose() * Fn * T1;
}

TwoViewResult reconstruct_two_view(const std::vector<Vec2>& px1, const std::vector<Vec2>& px2, const Mat33& K,
                                   const TwoViewOptions& o) {
  TwoViewResult res;
  const size_t n = std::min(px1.size(), px2.size());
  if (static_cast<int>(n) < std::max(o.min_matches, 8)) {
    res.failure = fmt::format("too few matches ({} < {})", n, std::max(o.min_matches, 8));
    return res;
  }
  // The same minimal sets for both models, drawn with a fixed seed.
  std::mt19937_64 rng(o.seed);
  std::vector<std::array<size_t, 8>> sets(static_cast<size_t>(o.ransac_iterations));
  std::vector<size_t> all(n);
  std::iota(all.begin(), all.end(), 0);
  for (auto& set : sets) {
    for (size_t k = 0; k < 8; ++k) {
      std::uniform_int_distribution<size_t> pick(k, n - 1);
      std::swap(all[k], all[pick(rng)]);
      set[k] = all[k];
    }
  }
  Scored best_h, best_f;
  auto run_h = [&] {
    std::vector<Vec2> a(8), b(8);
    std::vector<bool> in;
    for (const auto& set : sets) {
      for (size_t k = 0; k < 8; ++k) a[k] = px1[set[k]], b[k] = px2[set[k]];
      const Mat33 H = homography_dlt(a, b);
      if (!H.allFinite() || std::fabs(H.determinant()) < 1e-12) continue;
      const double s = score_homography(H, px1, px2, o.sigma_px, in);
      if (s > best_h.score) best_h = {H, s, in};
    }
  };
  auto run_f = [&] {
    std::vector<Vec2> a(8), b(8);
    std::vector<bool> in;
    for (const auto& set : sets) {
      for (size_t k = 0; k < 8; ++k) a[k] = px1[set[k]], b[k] = px2[set[k]];
      const Mat33 F = fundamental_8point(a, b);
      if (!F.allFinite()) continue;
      const double s = score_fundamental(F, px1, px2, o.sigma_px, in);
      if (s > best_f.score) best_f = {F, s, in};
    }
  };
  // The rotation-only model on the first two points of every set (two bearings fix a rotation).
  std::vector<Vec3> b1(n), b2(n);
  const Mat33 Kinv = K.inverse();
  for (size_t i = 0; i < n; ++i) {
    b1[i] = (Kinv * px1[i].homogeneous()).normalized();
    b2[i] = (Kinv * px2[i].homogeneous()).normalized();
  }
  Scored best_r;  // M: the rotation itself
  auto score_rotation = [&](const Mat33& R, std::vector<bool>& in) {
    return score_homography(K * R * Kinv, px1, px2, o.sigma_px, in);
  };
  auto run_r = [&] {
    std::vector<bool> in;
    for (const auto& set : sets) {
      const Mat33 R = rotation_from_bearings({b1[set[0]], b1[set[1]]}, {b2[set[0]], b2[set[1]]});
      if (!R.allFinite()) continue;
      const double s = score_rotation(R, in);
      if (s > best_r.score) best_r = {R, s, in};
    }
  };
  tbb::parallel_invoke(run_h, run_f, run_r);
  // Local optimization: re-fit each model on all of its inliers, kept when it scores better
  // (a minimal sample's model is noisy; the fit on hundreds of inliers is not).
  auto refit = [&](Scored& best, bool homography) {
    for (int round = 0; round < 3; ++round) {
      std::vector<Vec2> a, b;
      for (size_t i = 0; i < n; ++i)
        if (best.inliers.size() == n && best.inliers[i]) a.push_back(px1[i]), b.push_back(px2[i]);
      if (a.size() < 8) return;
      const Mat33 M = homography ? homography_dlt(a, b) : fundamental_8point(a, b);
      if (!M.allFinite()) return;
      std::vector<bool> in;
      const double s = homography ? score_homography(M, px1, px2, o.sigma_px, in)
                                  : score_fundamental(M, px1, px2, o.sigma_px, in);
      if (s <= best.score) return;
      best = {M, s, in};
    }
  };
  auto refit_rotation = [&] {
    for (int round = 0; round < 3; ++round) {
      std::vector<Vec3> a, b;
      for (size_t i = 0; i < n; ++i)
        if (best_r.inliers.size() == n && best_r.inliers[i]) a.push_back(b1[i]), b.push_back(b2[i]);
      if (a.size() < 2) return;
      const Mat33 R = rotation_from_bearings(a, b);
      std::vector<bool> in;
      const double s = score_rotation(R, in);
      if (!R.allFinite() || s <= best_r.score) return;
      best_r = {R, s, in};
    }
  };
  tbb::parallel_invoke([&] { refit(best_h, true); }, [&] { refit(best_f, false); }, refit_rotation);
  res.R_c2_c1_rotation = best_r.M;
  res.rotation_inliers = static_cast<int>(std::count(best_r.inliers.begin(), best_r.inliers.end(), true));
  if (best_h.score + best_f.score <= 0) {
    res.failure = "no geometric model fits the matches";
    return res;
  }
  res.score_ratio_h = best_h.score / (best_h.score + best_f.score);
  res.model = res.score_ratio_h > o.homography_ratio ? TwoViewModel::Homography : TwoViewModel::Fundamental;
  const Scored& chosen = res.model == TwoViewModel::Homography ? best_h : best_f;
  const auto hyps = res.model == TwoViewModel::Homography ? hypotheses_from_homography(chosen.M, K)
                                                          : hypotheses_from_fundamental(chosen.M, K);
  const char* model_name = res.model == TwoViewModel::Homography ? "homography" : "fundamental";
  const int n_inliers = static_cast<int>(std::count(chosen.inliers.begin(), chosen.inliers.end(), true));
  res.model_inliers = n_inliers;
  // Every failure below: a pure rotation when the rotation explains as much as the model does.
  auto fail = [&](std::string why) {
    res.rotation_only = res.rotation_inliers >= o.min_good_fraction * n_inliers;
    if (res.rotation_only) {
      why = fmt::format("pure rotation ({:.1f} deg): a rotation explains {} of the {} inliers; {}",
                        Eigen::AngleAxisd(res.R_c2_c1_rotation).angle() * 180.0 / M_PI, res.rotation_inliers,
                        n_inliers, why);
    }
    res.failure = std::move(why);
    return res;
  };
  if (hyps.empty()) {
    return fail(fmt::format("{} (R_H {:.2f}) has no motion with a baseline", model_name, res.score_ratio_h));
  }
  std::vector<CheckResult> checks;
  for (const auto& h : hyps) checks.push_back(check_motion(h, px1, px2, chosen.inliers, K, o));
  size_t best = 0;
  for (size_t i = 1; i < checks.size(); ++i)
    if (checks[i].n_good > checks[best].n_good) best = i;
  int second = 0;
  for (size_t i = 0; i < checks.size(); ++i)
    if (i != best) second = std::max(second, checks[i].n_good);
  const CheckResult& c = checks[best];
  const int min_good = std::max(static_cast<int>(o.min_good_fraction * n_inliers), o.min_triangulated);
  const double ambiguity = res.model == TwoViewModel::Homography ? o.homography_ambiguity_ratio : o.ambiguity_ratio;
  res.parallax_deg = c.parallax_deg;
  if (c.n_good < min_good) {
    return fail(fmt::format("{} (R_H {:.2f}): only {} of {} inliers triangulate well (need {})", model_name,
                            res.score_ratio_h, c.n_good, n_inliers, min_good));
  }
  if (second > ambiguity * c.n_good) {
    std::vector<size_t> order(checks.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return checks[a].n_good > checks[b].n_good; });
    for (size_t i : order) {
      if (checks[i].n_good <= ambiguity * c.n_good) break;
      res.ambiguous.push_back({SE3(hyps[i].R, hyps[i].t), checks[i].points, checks[i].good,
                               static_cast<int>(std::count(checks[i].good.begin(), checks[i].good.end(), true)),
                               checks[i].parallax_deg});
    }
    return fail(fmt::format("{} (R_H {:.2f}): ambiguous motion, two hypotheses explain {} and {} points",
                            model_name, res.score_ratio_h, c.n_good, second));
  }
  if (c.parallax_deg < o.min_parallax_deg) {
    return fail(fmt::format("{} (R_H {:.2f}): too little parallax ({:.2f} deg < {:.2f} deg)", model_name,
                            res.score_ratio_h, c.parallax_deg, o.min_parallax_deg));
  }
  res.ok = true;
  res.T_c2_c1 = SE3(hyps[best].R, hyps[best].t);
  res.points_c1 = c.points;
  res.triangulated = c.good;
  res.n_triangulated = static_cast<int>(std::count(c.good.begin(), c.good.end(), true));
  return res;
}

}  // namespace darkslam::geometry
