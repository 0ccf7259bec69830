#include "feature/matcher.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/error.h"

namespace darkslam::feature {

namespace {

void check_descriptors(const cv::Mat& d, const char* what) {
  if (!d.empty() && (d.type() != CV_8U || d.cols != 32)) {
    fail("matcher: {} descriptors of type {} with {} columns (expected N x 32 CV_8U)", what, d.type(), d.cols);
  }
}

}  // namespace

// Not under GCC's sanitizers: they instrument the clones' ifunc resolver, which the dynamic
// loader runs before the sanitizer's runtime is up (a segmentation fault at start-up).
#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__) && !defined(__SANITIZE_THREAD__) && \
    !defined(__SANITIZE_ADDRESS__)
#define DARKSLAM_POPCNT_CLONES __attribute__((target_clones("popcnt", "default")))
#else
#define DARKSLAM_POPCNT_CLONES
#endif

DARKSLAM_POPCNT_CLONES
int hamming256(const uint8_t* a, const uint8_t* b) {
  int d = 0;
  for (int k = 0; k < 4; ++k) {
    uint64_t x, y;
    std::memcpy(&x, a + 8 * k, 8);
    std::memcpy(&y, b + 8 * k, 8);
    d += std::popcount(x ^ y);
  }
  return d;
}

DARKSLAM_POPCNT_CLONES
void hamming256_many(const uint8_t* query, const uint8_t* rows, size_t n, size_t stride, int* out) {
  uint64_t q[4];
  std::memcpy(q, query, 32);
  for (size_t i = 0; i < n; ++i) {
    uint64_t r[4];
    std::memcpy(r, rows + i * stride, 32);
    out[i] = std::popcount(q[0] ^ r[0]) + std::popcount(q[1] ^ r[1]) + std::popcount(q[2] ^ r[2]) +
             std::popcount(q[3] ^ r[3]);
  }
}

std::vector<Match> match_brute_force(const cv::Mat& d1, const cv::Mat& d2, double ratio, bool cross_check,
                                     int max_distance) {
  check_descriptors(d1, "first");
  check_descriptors(d2, "second");
  std::vector<Match> out;
  if (d1.empty() || d2.empty()) return out;
  const int n1 = d1.rows, n2 = d2.rows;
  const bool contiguous = d2.isContinuous();
  std::vector<int> dist(static_cast<size_t>(n2));
  // Nearest neighbour of every i2 among d1, for the cross-check.
  std::vector<int> best_of_2(static_cast<size_t>(n2), -1), best_dist_of_2(static_cast<size_t>(n2), 257);
  std::vector<Match> candidates;
  candidates.reserve(static_cast<size_t>(n1));
  for (int i1 = 0; i1 < n1; ++i1) {
    const uint8_t* q = d1.ptr<uint8_t>(i1);
    if (contiguous) {
      hamming256_many(q, d2.ptr<uint8_t>(0), static_cast<size_t>(n2), d2.step[0], dist.data());
    } else {
      for (int i2 = 0; i2 < n2; ++i2) dist[static_cast<size_t>(i2)] = hamming256(q, d2.ptr<uint8_t>(i2));
    }
    int best = 257, second = 257, best_i2 = -1;
    for (int i2 = 0; i2 < n2; ++i2) {
      const int d = dist[static_cast<size_t>(i2)];
      if (d < best) {
        second = best;
        best = d;
        best_i2 = i2;
      } else if (d < second) {
        second = d;
      }
      if (d < best_dist_of_2[static_cast<size_t>(i2)]) {
        best_dist_of_2[static_cast<size_t>(i2)] = d;
        best_of_2[static_cast<size_t>(i2)] = i1;
      }
    }
    if (best > max_distance) continue;
    if (ratio < 1.0 && second <= 256 && static_cast<double>(best) >= ratio * second) continue;
    candidates.push_back({i1, best_i2, best});
  }
  for (const Match& m : candidates) {
    if (cross_check && best_of_2[static_cast<size_t>(m.i2)] != m.i1) continue;
    out.push_back(m);
  }
  return out;
}

std::vector<bool> rotation_consistent(const std::vector<float>& angle_differences_deg) {
  std::vector<int> bin(angle_differences_deg.size());
  std::vector<int> count(kRotationBins, 0);
  for (size_t i = 0; i < angle_differences_deg.size(); ++i) {
    float rot = std::fmod(angle_differences_deg[i], 360.0f);
    if (rot < 0) rot += 360.0f;
    int b = static_cast<int>(std::lround(rot * kRotationBins / 360.0f));
    if (b >= kRotationBins) b = 0;
    bin[i] = b;
    ++count[b];
  }
  // The three most populated bins (ties: lower bin first).
  int top[3] = {-1, -1, -1};
  for (int b = 0; b < kRotationBins; ++b) {
    if (count[b] == 0) continue;
    if (top[0] < 0 || count[b] > count[top[0]]) {
      top[2] = top[1], top[1] = top[0], top[0] = b;
    } else if (top[1] < 0 || count[b] > count[top[1]]) {
      top[2] = top[1], top[1] = b;
    } else if (top[2] < 0 || count[b] > count[top[2]]) {
      top[2] = b;
    }
  }
  if (top[0] >= 0) {
    const double floor = 0.1 * count[top[0]];
    if (top[1] >= 0 && count[top[1]] < floor) top[1] = top[2] = -1;
    if (top[2] >= 0 && count[top[2]] < floor) top[2] = -1;
  }
  std::vector<bool> keep(angle_differences_deg.size());
  for (size_t i = 0; i < keep.size(); ++i) keep[i] = bin[i] == top[0] || bin[i] == top[1] || bin[i] == top[2];
  return keep;
}

int match_for_initialization(const FrameFeatures& f1, const FrameFeatures& f2, std::vector<Vec2>& prev_matched_px,
                             std::vector<int>& matches12, double window, double nn_ratio, bool check_orientation,
                             int max_level) {
  if (prev_matched_px.size() != f1.size()) {
    fail("initialization matching: {} previous positions for {} keypoints", prev_matched_px.size(), f1.size());
  }
  matches12.assign(f1.size(), -1);
  std::vector<int> matches21(f2.size(), -1);
  std::vector<int> matched_distance(f2.size(), std::numeric_limits<int>::max());
  std::vector<int> candidates;
  for (int i1 = 0; i1 < static_cast<int>(f1.size()); ++i1) {
    const int level = f1.level(i1);
    if (level > max_level) continue;
    const Vec2& p = prev_matched_px[static_cast<size_t>(i1)];
    f2.features_in_area(p.x(), p.y(), window, level, level, candidates);
    int best = std::numeric_limits<int>::max(), second = best, best_i2 = -1;
    for (int i2 : candidates) {
      const int d = hamming256(f1.descriptor(i1), f2.descriptor(i2));
      if (matched_distance[static_cast<size_t>(i2)] <= d) continue;  // taken by a closer match
      if (d < best) {
        second = best;
        best = d;
        best_i2 = i2;
      } else if (d < second) {
        second = d;
      }
    }
    if (best > TH_LOW || static_cast<double>(best) >= nn_ratio * static_cast<double>(second)) continue;
    const int previous = matches21[static_cast<size_t>(best_i2)];
    if (previous >= 0) matches12[static_cast<size_t>(previous)] = -1;
    matches12[static_cast<size_t>(i1)] = best_i2;
    matches21[static_cast<size_t>(best_i2)] = i1;
    matched_distance[static_cast<size_t>(best_i2)] = best;
  }

  if (check_orientation) {
    std::vector<int> idx;
    std::vector<float> diffs;
    for (int i1 = 0; i1 < static_cast<int>(f1.size()); ++i1) {
      const int i2 = matches12[static_cast<size_t>(i1)];
      if (i2 < 0) continue;
      idx.push_back(i1);
      diffs.push_back(f1.angle(i1) - f2.angle(i2));
    }
    const std::vector<bool> keep = rotation_consistent(diffs);
    for (size_t k = 0; k < idx.size(); ++k) {
      if (!keep[k]) matches12[static_cast<size_t>(idx[k])] = -1;
    }
  }

  int n = 0;
  for (int i1 = 0; i1 < static_cast<int>(f1.size()); ++i1) {
    const int i2 = matches12[static_cast<size_t>(i1)];
    if (i2 < 0) continue;
    prev_matched_px[static_cast<size_t>(i1)] = f2.undistorted_px[static_cast<size_t>(i2)];
    ++n;
  }
  return n;
}

namespace {

// The smallest distance among candidates away from the best one's place (distances[k] is
// candidates[k]'s; -1: taken).
int distinct_second(const FrameFeatures& frame, const std::vector<int>& candidates, const std::vector<int>& distances,
                    int best_i, double sigmas) {
  int second = std::numeric_limits<int>::max();
  for (size_t k = 0; k < candidates.size(); ++k) {
    const int i = candidates[k];
    if (i == best_i || distances[k] < 0 || distances[k] >= second || same_place(frame, i, best_i, sigmas)) continue;
    second = distances[k];
  }
  return second;
}

std::vector<int> projection_search(const std::vector<ProjectionQuery>& queries, const FrameFeatures& frame,
                                   const ProjectionSearchOptions& options, const std::vector<uint8_t>* taken) {
  std::vector<int> result(queries.size(), -1);
  std::vector<int> distance(queries.size(), std::numeric_limits<int>::max());
  if (frame.empty() || frame.levels.n_levels == 0) return result;
  std::vector<int> candidates, distances;
  for (size_t q = 0; q < queries.size(); ++q) {
    const ProjectionQuery& query = queries[q];
    if (query.descriptor == nullptr || !std::isfinite(query.px.x()) || !std::isfinite(query.px.y())) continue;
    const int level = frame.levels.clamp_level(query.level);
    const double r = options.radius * query.radius_factor * frame.levels.scale[static_cast<size_t>(level)];
    const int min_level = std::max(0, level - options.levels_below);
    const int max_level = level + options.levels_above;
    frame.features_in_area(query.px.x(), query.px.y(), r, min_level, max_level, candidates);
    int best = std::numeric_limits<int>::max(), second = best, best_level = -1, second_level = -1, best_i = -1;
    const bool keep_distances = options.distinct_sigmas > 0;
    if (keep_distances) distances.assign(candidates.size(), -1);
    for (size_t k = 0; k < candidates.size(); ++k) {
      const int i = candidates[k];
      if (taken != nullptr && (*taken)[static_cast<size_t>(i)]) continue;
      const int d = hamming256(query.descriptor, frame.descriptor(i));
      if (keep_distances) distances[k] = d;
      if (d < best) {
        second = best, second_level = best_level;
        best = d, best_level = frame.level(i), best_i = i;
      } else if (d < second) {
        second = d, second_level = frame.level(i);
      }
    }
    if (best_i < 0 || best > options.max_distance) continue;
    if (options.distinct_sigmas > 0) {
      second = distinct_second(frame, candidates, distances, best_i, options.distinct_sigmas);
      if (static_cast<double>(best) > options.nn_ratio * static_cast<double>(second)) continue;
    } else if (best_level == second_level && static_cast<double>(best) > options.nn_ratio * static_cast<double>(second)) {
      continue;
    }
    result[q] = best_i;
    distance[q] = best;
  }

  if (options.unique) {
    // A keypoint answers the query it matches best (ties: the earlier query).
    std::vector<int> owner(frame.size(), -1);
    for (size_t q = 0; q < queries.size(); ++q) {
      const int i = result[q];
      if (i < 0) continue;
      int& o = owner[static_cast<size_t>(i)];
      if (o < 0) {
        o = static_cast<int>(q);
      } else if (distance[q] < distance[static_cast<size_t>(o)]) {
        result[static_cast<size_t>(o)] = -1;
        o = static_cast<int>(q);
      } else {
        result[q] = -1;
      }
    }
  }

  if (options.check_orientation) {
    std::vector<size_t> idx;
    std::vector<float> diffs;
    for (size_t q = 0; q < queries.size(); ++q) {
      if (result[q] < 0 || queries[q].angle_deg < 0) continue;
      idx.push_back(q);
      diffs.push_back(queries[q].angle_deg - frame.angle(result[q]));
    }
    const std::vector<bool> keep = rotation_consistent(diffs);
    for (size_t k = 0; k < idx.size(); ++k) {
      if (!keep[k]) result[idx[k]] = -1;
    }
  }
  return result;
}

}  // namespace

std::vector<int> search_by_projection(const std::vector<ProjectionQuery>& queries, const FrameFeatures& frame,
                                      const ProjectionSearchOptions& options) {
  return projection_search(queries, frame, options, nullptr);
}

std::vector<int> search_by_projection(const std::vector<ProjectionQuery>& queries, const FrameFeatures& frame,
                                      const ProjectionSearchOptions& options, std::vector<uint8_t>& taken) {
  if (taken.size() != frame.size()) fail("projection search: {} taken flags for {} keypoints", taken.size(), frame.size());
  std::vector<int> result = projection_search(queries, frame, options, &taken);
  for (int i : result) {
    if (i >= 0) taken[static_cast<size_t>(i)] = 1;
  }
  return result;
}

bool same_place(const FrameFeatures& frame, int a, int b, double sigmas) {
  const int level = std::max(frame.level(a), frame.level(b));
  const double r2 = sigmas * sigmas * frame.levels.sigma2[static_cast<size_t>(level)];
  return (frame.undistorted_px[static_cast<size_t>(a)] - frame.undistorted_px[static_cast<size_t>(b)]).squaredNorm() <= r2;
}

}  // namespace darkslam::feature
