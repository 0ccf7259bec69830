// Pairwise matchers between two feature sets: the epipolar search for triangulation and the
// group (bag-of-words node) guided matching.
#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/SVD>

#include "common/error.h"
#include "feature/matcher.h"

namespace darkslam::feature {

namespace {

Mat33 skew(const Vec3& v) {
  Mat33 m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

void check_flags(const std::vector<uint8_t>* flags, size_t n, const char* what) {
  if (flags != nullptr && flags->size() != n) fail("matcher: {} flags for {} keypoints ({})", flags->size(), n, what);
}

bool usable(const std::vector<uint8_t>* flags, int i) { return flags == nullptr || (*flags)[static_cast<size_t>(i)]; }

// One match per keypoint of the second set (the smaller distance wins, ties the smaller i1),
// then the rotation check; sorted by i1.
std::vector<Match> finish(std::vector<Match> proposals, const FrameFeatures& f1, const FrameFeatures& f2,
                          bool check_orientation) {
  std::sort(proposals.begin(), proposals.end(), [](const Match& a, const Match& b) {
    return a.i2 != b.i2 ? a.i2 < b.i2 : (a.distance != b.distance ? a.distance < b.distance : a.i1 < b.i1);
  });
  std::vector<Match> unique;
  for (const Match& m : proposals) {
    if (unique.empty() || unique.back().i2 != m.i2) unique.push_back(m);
  }
  if (check_orientation && !unique.empty()) {
    std::vector<float> diffs;
    diffs.reserve(unique.size());
    for (const Match& m : unique) diffs.push_back(f1.angle(m.i1) - f2.angle(m.i2));
    const std::vector<bool> keep = rotation_consistent(diffs);
    std::vector<Match> kept;
    for (size_t k = 0; k < unique.size(); ++k) {
      if (keep[k]) kept.push_back(unique[k]);
    }
    unique.swap(kept);
  }
  std::sort(unique.begin(), unique.end(), [](const Match& a, const Match& b) { return a.i1 < b.i1; });
  return unique;
}

// Candidate lists: for each i1, the i2 it may be compared with (all, or those sharing a group).
template <typename Visit>
void for_each_candidate_set(const FrameFeatures& f1, const FrameFeatures& f2, const FeatureGroups* groups1,
                            const FeatureGroups* groups2, Visit visit) {
  if (groups1 == nullptr || groups2 == nullptr) {
    std::vector<int> all(f2.size());
    for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
    for (int i1 = 0; i1 < static_cast<int>(f1.size()); ++i1) visit(i1, all);
    return;
  }
  // Walk both sorted maps together (DBoW2's FeatureVector intersection).
  auto a = groups1->begin();
  auto b = groups2->begin();
  while (a != groups1->end() && b != groups2->end()) {
    if (a->first < b->first) {
      ++a;
    } else if (b->first < a->first) {
      ++b;
    } else {
      for (int i1 : a->second) {
        if (i1 < 0 || i1 >= static_cast<int>(f1.size())) fail("matcher: group index {} outside {} features", i1, f1.size());
        visit(i1, b->second);
      }
      ++a, ++b;
    }
  }
}

}  // namespace

EpipolarGeometry epipolar_geometry(const SE3& T_c1_w, const SE3& T_c2_w, const Mat33& K) {
  // x1 = R12 x2 + t12 for points in camera frames; E12 = [t12]x R12, F12 = K^-T E12 K^-1
  // (Hartley & Zisserman, Sec. 9.2, with the roles of the images as in ORB-SLAM2).
  const SE3 T_1_2 = T_c1_w * T_c2_w.inverse();
  const Mat33 K_inv = K.inverse();
  EpipolarGeometry g;
  g.F12 = K_inv.transpose() * skew(T_1_2.translation()) * T_1_2.rotation() * K_inv;
  const Vec3 c1_in_2 = T_c2_w * T_c1_w.inverse().translation();
  if (std::abs(c1_in_2.z()) > 1e-9 * std::max(1.0, c1_in_2.norm())) {  // else the epipole is at infinity
    const Vec3 e = K * c1_in_2;
    g.epipole2 = Vec2(e.x() / e.z(), e.y() / e.z());
  }
  return g;
}

EpipolarGeometry epipolar_geometry(const Mat33& F12) {
  EpipolarGeometry g;
  g.F12 = F12;
  const Eigen::JacobiSVD<Mat33> svd(F12, Eigen::ComputeFullV);
  const Vec3 e = svd.matrixV().col(2);
  if (std::abs(e.z()) > 1e-12 * e.norm()) g.epipole2 = Vec2(e.x() / e.z(), e.y() / e.z());
  return g;
}

std::vector<Match> search_epipolar(const FrameFeatures& f1, const FrameFeatures& f2, const EpipolarGeometry& geometry,
                                   const EpipolarSearchOptions& options, const std::vector<uint8_t>* usable1,
                                   const std::vector<uint8_t>* usable2, const FeatureGroups* groups1,
                                   const FeatureGroups* groups2) {
  check_flags(usable1, f1.size(), "first set");
  check_flags(usable2, f2.size(), "second set");
  std::vector<Match> proposals;
  const Mat33& F = geometry.F12;
  constexpr int kNone = std::numeric_limits<int>::max();
  std::vector<int> best_i2(f1.size(), -1), best_d(f1.size(), kNone), second_d(f1.size(), kNone);
  const bool ratio_test = options.nn_ratio < 1.0;
  // Without groups every pair is compared: one bulk distance row per keypoint of f1.
  const bool all_pairs = (groups1 == nullptr || groups2 == nullptr) && !f2.empty() && f2.descriptors.isContinuous();
  std::vector<int> dist(all_pairs ? f2.size() : 0);
  for_each_candidate_set(f1, f2, groups1, groups2, [&](int i1, const std::vector<int>& candidates) {
    if (!usable(usable1, i1)) return;
    const Vec2& x1 = f1.undistorted_px[static_cast<size_t>(i1)];
    // Epipolar line of x1 in image 2: l2 = F12^T x1.
    const Vec3 l = F.transpose() * Vec3(x1.x(), x1.y(), 1.0);
    const double line_norm2 = l.x() * l.x() + l.y() * l.y();
    if (!(line_norm2 > 0)) return;
    const uint8_t* q = f1.descriptor(i1);
    if (all_pairs) hamming256_many(q, f2.descriptor(0), f2.size(), f2.descriptors.step[0], dist.data());
    auto& best = best_d[static_cast<size_t>(i1)];
    auto& second = second_d[static_cast<size_t>(i1)];
    auto& best_index = best_i2[static_cast<size_t>(i1)];
    for (int i2 : candidates) {
      if (!usable(usable2, i2)) continue;
      const int d = all_pairs ? dist[static_cast<size_t>(i2)] : hamming256(q, f2.descriptor(i2));
      if (d > options.max_distance || d >= (ratio_test ? second : best)) continue;
      const Vec2& x2 = f2.undistorted_px[static_cast<size_t>(i2)];
      const int level2 = f2.level(i2);
      if (geometry.epipole2) {
        const double r2 = options.epipole_radius * options.epipole_radius * f2.levels.scale[static_cast<size_t>(level2)];
        if ((x2 - *geometry.epipole2).squaredNorm() < r2) continue;
      }
      const double num = l.x() * x2.x() + l.y() * x2.y() + l.z();
      if (num * num / line_norm2 >= options.chi2 * f2.levels.sigma2[static_cast<size_t>(level2)]) continue;
      // A candidate at the best one's place (within distinct_sigmas of the coarser level) is
      // the same corner: it may replace the best but is no rival.
      const bool duplicate = ratio_test && best_index >= 0 && same_place(f2, i2, best_index, options.distinct_sigmas);
      if (d < best) {
        if (best_index >= 0 && !duplicate) second = best;
        best = d;
        best_index = i2;
      } else if (!duplicate) {
        second = d;
      }
    }
  });
  for (int i1 = 0; i1 < static_cast<int>(f1.size()); ++i1) {
    const size_t k = static_cast<size_t>(i1);
    if (best_i2[k] < 0) continue;
    if (ratio_test && second_d[k] != kNone && !(best_d[k] < options.nn_ratio * second_d[k])) continue;
    proposals.push_back({i1, best_i2[k], best_d[k]});
  }
  return finish(std::move(proposals), f1, f2, options.check_orientation);
}

std::vector<Match> match_by_groups(const FrameFeatures& f1, const FeatureGroups& groups1, const FrameFeatures& f2,
                                   const FeatureGroups& groups2, const GroupMatchOptions& options,
                                   const std::vector<uint8_t>* usable1, const std::vector<uint8_t>* usable2) {
  check_flags(usable1, f1.size(), "first set");
  check_flags(usable2, f2.size(), "second set");
  constexpr int kNone = std::numeric_limits<int>::max();
  std::vector<int> best_i2(f1.size(), -1), best_d(f1.size(), kNone), second_d(f1.size(), kNone);
  for_each_candidate_set(f1, f2, &groups1, &groups2, [&](int i1, const std::vector<int>& candidates) {
    if (!usable(usable1, i1)) return;
    const uint8_t* q = f1.descriptor(i1);
    auto& best = best_d[static_cast<size_t>(i1)];
    auto& second = second_d[static_cast<size_t>(i1)];
    for (int i2 : candidates) {
      if (i2 < 0 || i2 >= static_cast<int>(f2.size())) fail("matcher: group index {} outside {} features", i2, f2.size());
      if (!usable(usable2, i2)) continue;
      const int d = hamming256(q, f2.descriptor(i2));
      if (d < best) {
        second = best;
        best = d;
        best_i2[static_cast<size_t>(i1)] = i2;
      } else if (d < second) {
        second = d;
      }
    }
  });
  std::vector<Match> proposals;
  for (int i1 = 0; i1 < static_cast<int>(f1.size()); ++i1) {
    const size_t k = static_cast<size_t>(i1);
    if (best_i2[k] < 0 || best_d[k] > options.max_distance) continue;
    if (second_d[k] != kNone && static_cast<double>(best_d[k]) >= options.nn_ratio * second_d[k]) continue;
    proposals.push_back({i1, best_i2[k], best_d[k]});
  }
  return finish(std::move(proposals), f1, f2, options.check_orientation);
}

}  // namespace darkslam::feature
