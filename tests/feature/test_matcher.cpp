#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <set>

#include "common/error.h"
#include "feature/matcher.h"
#include "synthetic_features.h"

using namespace darkslam;
using namespace darkslam::feature;

namespace {

// Stacks rows into one descriptor matrix.
cv::Mat stack(const std::vector<cv::Mat>& rows) {
  cv::Mat out;
  cv::vconcat(rows, out);
  return out;
}

}  // namespace

TEST(Hamming, AgreesWithOpenCV) {
  std::mt19937 rng(1);
  const cv::Mat a = test::random_descriptors(64, rng), b = test::random_descriptors(64, rng);
  std::vector<int> many(64);
  for (int i = 0; i < 64; ++i) {
    hamming256_many(a.ptr<uint8_t>(i), b.ptr<uint8_t>(0), 64, b.step[0], many.data());
    for (int j = 0; j < 64; ++j) {
      const int expected = static_cast<int>(cv::norm(a.row(i), b.row(j), cv::NORM_HAMMING));
      ASSERT_EQ(hamming256(a, i, b, j), expected);
      ASSERT_EQ(many[static_cast<size_t>(j)], expected);
    }
  }
  EXPECT_EQ(hamming256(a, 3, a, 3), 0);
  EXPECT_EQ(hamming256(a.ptr<uint8_t>(0), test::flip_bits(a, 0, 37, rng).ptr<uint8_t>(0)), 37);
}

// 200 true pairs (10 bits of noise, shuffled) among 60 + 60 unrelated descriptors.
TEST(BruteForce, FindsTheTruePairsAndNoOutliers) {
  std::mt19937 rng(2);
  const int n = 200, outliers = 60;
  const cv::Mat base = test::random_descriptors(n, rng);
  std::vector<int> perm(n);
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), rng);  // row k of d2 is the partner of row perm[k] of d1
  std::vector<cv::Mat> rows2;
  for (int k = 0; k < n; ++k) rows2.push_back(test::flip_bits(base, perm[static_cast<size_t>(k)], 10, rng));
  rows2.push_back(test::random_descriptors(outliers, rng));
  const cv::Mat d1 = stack({base, test::random_descriptors(outliers, rng)});
  const cv::Mat d2 = stack(rows2);
  std::vector<int> truth(static_cast<size_t>(d1.rows), -1);
  for (int k = 0; k < n; ++k) truth[static_cast<size_t>(perm[static_cast<size_t>(k)])] = k;

  const auto matches = match_brute_force(d1, d2, 0.8, true);
  int correct = 0;
  for (const Match& m : matches) {
    ASSERT_EQ(truth[static_cast<size_t>(m.i1)], m.i2) << "wrong match " << m.i1 << " -> " << m.i2;
    EXPECT_EQ(m.distance, 10);
    ++correct;
  }
  EXPECT_EQ(correct, n);
  // Without the ratio test, cross-check and a distance cap, outliers pair up with something.
  const auto loose = match_brute_force(d1, d2, 1.0, false);
  EXPECT_EQ(loose.size(), static_cast<size_t>(d1.rows));
  const auto capped = match_brute_force(d1, d2, 1.0, false, TH_LOW);
  EXPECT_EQ(capped.size(), static_cast<size_t>(n));
}

TEST(BruteForce, CrossCheckKeepsOnlyMutualNearestNeighbours) {
  std::mt19937 rng(3);
  const cv::Mat target = test::random_descriptors(1, rng);
  // Two candidates for the same target: 5 and 9 bits away.
  const cv::Mat d1 = stack({test::flip_bits(target, 0, 9, rng), test::flip_bits(target, 0, 5, rng)});
  const auto crossed = match_brute_force(d1, target, 1.0, true);
  ASSERT_EQ(crossed.size(), 1u);
  EXPECT_EQ(crossed[0], (Match{1, 0, 5}));
  EXPECT_EQ(match_brute_force(d1, target, 1.0, false).size(), 2u);
  EXPECT_THROW(match_brute_force(cv::Mat(2, 16, CV_8U), target), Error);
}

TEST(RotationHistogram, KeepsTheDominantRotations) {
  std::vector<float> diffs;
  for (int i = 0; i < 100; ++i) diffs.push_back(30.0f + static_cast<float>(i % 5));  // one bin
  for (int i = 0; i < 30; ++i) diffs.push_back(-60.0f);                                 // a second bin
  for (int i = 0; i < 5; ++i) diffs.push_back(150.0f);                                  // < 10% of the first
  for (int i = 0; i < 20; ++i) diffs.push_back(200.0f + 9.0f * static_cast<float>(i));  // scattered
  const auto keep = rotation_consistent(diffs);
  for (int i = 0; i < 130; ++i) EXPECT_TRUE(keep[static_cast<size_t>(i)]) << i;
  for (int i = 130; i < 135; ++i) EXPECT_FALSE(keep[static_cast<size_t>(i)]) << i;
  int scattered_kept = 0;
  for (size_t i = 135; i < diffs.size(); ++i) scattered_kept += keep[i];
  EXPECT_LE(scattered_kept, 2);  // at most the third bin
}

// A frame of 300 keypoints; queries predict 150 of them (1 px noise, 15 bits of descriptor
// noise), 50 queries carry unrelated descriptors, 20 predict a position 40 px off.
TEST(ProjectionSearch, MatchesPredictedFeaturesAndRejectsOutliers) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> ux(20, 620), uy(20, 460), noise(-1, 1);
  std::uniform_int_distribution<int> level(0, 5);
  const int n = 300;
  std::vector<cv::KeyPoint> kps;
  for (int i = 0; i < n; ++i) kps.push_back(test::keypoint(ux(rng), uy(rng), level(rng)));
  const cv::Mat d = test::random_descriptors(n, rng);
  const FrameFeatures frame = test::make_features(kps, d);

  std::vector<cv::Mat> query_desc;
  std::vector<ProjectionQuery> queries;
  std::vector<int> truth;
  for (int i = 0; i < 150; ++i) {
    query_desc.push_back(test::flip_bits(d, i, 15, rng));
    truth.push_back(i);
  }
  for (int i = 0; i < 50; ++i) {
    query_desc.push_back(test::random_descriptors(1, rng));
    truth.push_back(-1);
  }
  for (int i = 150; i < 170; ++i) {
    query_desc.push_back(test::flip_bits(d, i, 15, rng));
    truth.push_back(-1);
  }
  for (size_t q = 0; q < truth.size(); ++q) {
    ProjectionQuery query;
    const int src = q < 150 ? static_cast<int>(q) : (q < 200 ? static_cast<int>(q % n) : static_cast<int>(q) - 50);
    query.px = frame.undistorted_px[static_cast<size_t>(src)] + Vec2(noise(rng), noise(rng));
    if (q >= 200) query.px += Vec2(40, 0);
    query.level = frame.level(src);
    query.descriptor = query_desc[q].ptr<uint8_t>(0);
    queries.push_back(query);
  }
  ProjectionSearchOptions options;
  options.radius = 4;
  const auto result = search_by_projection(queries, frame, options);
  ASSERT_EQ(result.size(), queries.size());
  int found = 0;
  for (size_t q = 0; q < queries.size(); ++q) {
    if (truth[q] < 0) {
      EXPECT_EQ(result[q], -1) << "outlier query " << q;
    } else {
      EXPECT_TRUE(result[q] == -1 || result[q] == truth[q]) << "query " << q << " -> " << result[q];
      found += result[q] == truth[q];
    }
  }
  EXPECT_GE(found, 145);

  // The taken variant skips flagged keypoints and flags what it matched.
  std::vector<uint8_t> taken(frame.size(), 0);
  for (int i = 0; i < 50; ++i) taken[static_cast<size_t>(i)] = 1;
  const auto untaken = search_by_projection(queries, frame, options, taken);
  for (size_t q = 0; q < 50; ++q) EXPECT_EQ(untaken[q], -1);
  for (size_t q = 50; q < 150; ++q) {
    if (untaken[q] >= 0) {
      EXPECT_TRUE(taken[static_cast<size_t>(untaken[q])]);
    }
  }
  EXPECT_EQ(std::count(taken.begin(), taken.end(), 1), 50 + std::count_if(untaken.begin(), untaken.end(), [](int i) { return i >= 0; }));
}

TEST(ProjectionSearch, WindowScalesWithLevelAndKeypointsAnswerOnce) {
  std::mt19937 rng(5);
  const cv::Mat d = test::random_descriptors(2, rng);
  const FrameFeatures frame = test::make_features({test::keypoint(100, 100, 0), test::keypoint(300, 300, 4)}, d);
  const cv::Mat near0 = test::flip_bits(d, 0, 8, rng), near1 = test::flip_bits(d, 1, 8, rng);
  ProjectionSearchOptions options;
  options.radius = 4;  // level 4: 4 * 1.2^4 = 8.3 px
  options.levels_above = 0;
  std::vector<ProjectionQuery> queries(2);
  queries[0] = {Vec2(106, 100), 0, near0.ptr<uint8_t>(0)};  // 6 px off at level 0: outside
  queries[1] = {Vec2(306, 300), 4, near1.ptr<uint8_t>(0)};  // 6 px off at level 4: inside
  auto r = search_by_projection(queries, frame, options);
  EXPECT_EQ(r[0], -1);
  EXPECT_EQ(r[1], 1);
  queries[0].radius_factor = 2.0;
  EXPECT_EQ(search_by_projection(queries, frame, options)[0], 0);

  // Two queries for one keypoint: the closer descriptor wins unless sharing is allowed.
  const cv::Mat far0 = test::flip_bits(d, 0, 30, rng);
  std::vector<ProjectionQuery> twice = {{Vec2(100, 100), 0, far0.ptr<uint8_t>(0)}, {Vec2(101, 100), 0, near0.ptr<uint8_t>(0)}};
  r = search_by_projection(twice, frame, options);
  EXPECT_EQ(r, (std::vector<int>{-1, 0}));
  options.unique = false;
  r = search_by_projection(twice, frame, options);
  EXPECT_EQ(r, (std::vector<int>{0, 0}));
}

TEST(ProjectionSearch, RatioTestAppliesWithinALevelOnly) {
  std::mt19937 rng(6);
  const cv::Mat base = test::random_descriptors(1, rng);
  const cv::Mat query = test::flip_bits(base, 0, 20, rng);
  // Two look-alikes 2 px apart: distances 20 and ~22 from the query.
  auto frame_with_levels = [&](int level_b) {
    const cv::Mat d = stack({base, test::flip_bits(query, 0, 22, rng)});
    return test::make_features({test::keypoint(200, 200, 1), test::keypoint(202, 200, level_b)}, d);
  };
  ProjectionSearchOptions options;
  options.radius = 5;
  options.levels_above = 1;
  const std::vector<ProjectionQuery> q = {{Vec2(201, 200), 1, query.ptr<uint8_t>(0)}};
  EXPECT_EQ(search_by_projection(q, frame_with_levels(1), options)[0], -1) << "ambiguous within a level";
  EXPECT_EQ(search_by_projection(q, frame_with_levels(2), options)[0], 0) << "different levels: no ratio test";
}

// Repeated texture: a look-alike elsewhere in the window rejects the match at any level; the
// same corner found again at the next level (at the same place) does not.
TEST(ProjectionSearch, DistinctPlaceRatioTestRejectsLookAlikesOnly) {
  std::mt19937 rng(16);
  const cv::Mat base = test::random_descriptors(1, rng);
  const cv::Mat query = test::flip_bits(base, 0, 20, rng);
  const cv::Mat rival = test::flip_bits(query, 0, 22, rng);
  ProjectionSearchOptions options;
  options.radius = 30;
  options.levels_above = 1;
  const std::vector<ProjectionQuery> q = {{Vec2(200, 200), 1, query.ptr<uint8_t>(0)}};
  // The look-alike 20 px away at the next level: ORB-SLAM2's test (same level only) keeps it.
  const FrameFeatures periodic =
      test::make_features({test::keypoint(200, 200, 1), test::keypoint(220, 200, 2)}, stack({base, rival}));
  EXPECT_EQ(search_by_projection(q, periodic, options)[0], 0);
  options.distinct_sigmas = 3.0;
  EXPECT_EQ(search_by_projection(q, periodic, options)[0], -1) << "a look-alike elsewhere in the window";
  // The same corner at the next level, 1 px off: no rival.
  const FrameFeatures same_corner =
      test::make_features({test::keypoint(200, 200, 1), test::keypoint(201, 200, 2)}, stack({base, rival}));
  EXPECT_EQ(search_by_projection(q, same_corner, options)[0], 0);
  // A distinct keypoint far worse than the best is no rival either.
  const FrameFeatures distinctive = test::make_features({test::keypoint(200, 200, 1), test::keypoint(220, 200, 2)},
                                                        stack({base, test::flip_bits(query, 0, 90, rng)}));
  EXPECT_EQ(search_by_projection(q, distinctive, options)[0], 0);
}

TEST(ProjectionSearch, OrientationCheckDropsInconsistentMatches) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(20, 620), uy(20, 460);
  std::vector<cv::KeyPoint> kps;
  for (int i = 0; i < 100; ++i) kps.push_back(test::keypoint(ux(rng), uy(rng), 0, static_cast<float>(3.6 * i)));
  const cv::Mat d = test::random_descriptors(100, rng);
  const FrameFeatures frame = test::make_features(kps, d);
  std::vector<cv::Mat> qd;
  std::vector<ProjectionQuery> queries;
  for (int i = 0; i < 100; ++i) {
    qd.push_back(test::flip_bits(d, i, 5, rng));
    // 90 queries see the keypoint rotated by +20 degrees, 10 by scattered other angles.
    const float angle = kps[static_cast<size_t>(i)].angle + (i < 90 ? 20.0f : 60.0f + 30.0f * static_cast<float>(i - 90));
    queries.push_back({frame.undistorted_px[static_cast<size_t>(i)], 0, qd.back().ptr<uint8_t>(0), 1.0, angle});
  }
  ProjectionSearchOptions options;
  options.radius = 3;
  options.check_orientation = true;
  const auto r = search_by_projection(queries, frame, options);
  for (int i = 0; i < 90; ++i) EXPECT_EQ(r[static_cast<size_t>(i)], i);
  for (int i = 90; i < 100; ++i) EXPECT_EQ(r[static_cast<size_t>(i)], -1);
  options.check_orientation = false;
  const auto all = search_by_projection(queries, frame, options);
  EXPECT_EQ(std::count(all.begin(), all.end(), -1), 0);
}

// f2 is f1 moved by 25 px with 5 degrees of in-plane rotation of every patch; 40 of f1's
// keypoints have no partner, 20 partners are rotated by 100 degrees instead (outliers for the
// rotation histogram), and 30 keypoints at level 1 must be ignored.
TEST(InitializationSearch, FollowsTheMotionAndRejectsInconsistentRotation) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> ux(40, 600), uy(40, 440), jitter(-1.5, 1.5);
  const int n = 300;
  std::vector<cv::KeyPoint> k1, k2;
  std::vector<cv::Mat> rows2;
  const cv::Mat d1 = test::random_descriptors(n, rng);
  std::vector<int> truth(n, -1);
  for (int i = 0; i < n; ++i) {
    const double x = ux(rng), y = uy(rng);
    const int level = i >= 270 ? 1 : 0;
    k1.push_back(test::keypoint(x, y, level, static_cast<float>((i * 37) % 360)));
    if (i >= 230 && i < 270) continue;  // no partner
    const float rot = (i >= 200 && i < 220) ? 100.0f : 5.0f;
    truth[static_cast<size_t>(i)] = static_cast<int>(k2.size());
    k2.push_back(test::keypoint(x + 25 + jitter(rng), y - 10 + jitter(rng), level,
                                std::fmod(k1.back().angle - rot + 360.0f, 360.0f)));
    rows2.push_back(test::flip_bits(d1, i, 12, rng));
  }
  for (int i = 0; i < 40; ++i) {  // unrelated features in f2
    k2.push_back(test::keypoint(ux(rng), uy(rng), 0, 0));
    rows2.push_back(test::random_descriptors(1, rng));
  }
  const FrameFeatures f1 = test::make_features(k1, d1), f2 = test::make_features(k2, stack(rows2));
  std::vector<Vec2> prev = f1.undistorted_px;
  std::vector<int> matches;
  const int count = match_for_initialization(f1, f2, prev, matches, 100, 0.9, true);
  int correct = 0;
  for (int i = 0; i < n; ++i) {
    const int m = matches[static_cast<size_t>(i)];
    if (m < 0) {
      EXPECT_EQ(prev[static_cast<size_t>(i)], f1.undistorted_px[static_cast<size_t>(i)]);
      continue;
    }
    ASSERT_EQ(m, truth[static_cast<size_t>(i)]) << "keypoint " << i;
    EXPECT_FALSE(i >= 200 && i < 220) << "rotation outlier " << i << " kept";
    EXPECT_LT(i, 270) << "level-1 keypoint matched";
    EXPECT_EQ(prev[static_cast<size_t>(i)], f2.undistorted_px[static_cast<size_t>(m)]);
    ++correct;
  }
  EXPECT_EQ(count, correct);
  EXPECT_GE(correct, 190);  // of the 200 consistent pairs at level 0

  // Without the histogram the rotated pairs come back.
  prev = f1.undistorted_px;
  match_for_initialization(f1, f2, prev, matches, 100, 0.9, false);
  int rotated = 0;
  for (int i = 200; i < 220; ++i) rotated += matches[static_cast<size_t>(i)] == truth[static_cast<size_t>(i)];
  EXPECT_GE(rotated, 18);
  // A window too small for the 27 px motion finds nothing.
  prev = f1.undistorted_px;
  EXPECT_EQ(match_for_initialization(f1, f2, prev, matches, 10, 0.9, true), 0);
}

// Coarser levels take part up to max_level, each keypoint matched within its own level: a
// level-2 keypoint's twin at level 0 (the same descriptor, the same place) is no candidate.
TEST(InitializationSearch, MatchesCoarserLevelsWithinTheirOwnLevel) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> ux(40, 600), uy(40, 440);
  const int n = 200;
  std::vector<cv::KeyPoint> k1, k2;
  std::vector<cv::Mat> rows2;
  const cv::Mat d1 = test::random_descriptors(n, rng);
  std::vector<int> truth(n, -1);
  for (int i = 0; i < n; ++i) {
    const double x = ux(rng), y = uy(rng);
    const int level = i < 100 ? 0 : 2;
    k1.push_back(test::keypoint(x, y, level, 0));
    truth[static_cast<size_t>(i)] = static_cast<int>(k2.size());
    k2.push_back(test::keypoint(x + 20, y + 5, level, 0));
    rows2.push_back(test::flip_bits(d1, i, 12, rng));
    if (level == 2 && i < 120) {  // an exact twin one level-0 pixel away, at the wrong level
      k2.push_back(test::keypoint(x + 21, y + 5, 0, 0));
      rows2.push_back(d1.row(i).clone());
    }
  }
  const FrameFeatures f1 = test::make_features(k1, d1), f2 = test::make_features(k2, stack(rows2));
  for (const int max_level : {0, 2}) {
    std::vector<Vec2> prev = f1.undistorted_px;
    std::vector<int> matches;
    match_for_initialization(f1, f2, prev, matches, 100, 0.9, true, max_level);
    int coarse = 0;
    for (int i = 0; i < n; ++i) {
      const int m = matches[static_cast<size_t>(i)];
      if (m < 0) continue;
      EXPECT_EQ(m, truth[static_cast<size_t>(i)]) << "keypoint " << i << ", max_level " << max_level;
      coarse += i >= 100;
    }
    if (max_level == 0) EXPECT_EQ(coarse, 0) << "the finest level only";
    if (max_level == 2) EXPECT_GE(coarse, 95) << "of the 100 level-2 pairs";
  }
}

namespace {

// Two views of 300 points; camera 2 moved 0.3 m sideways and turned 5 degrees.
struct TwoViews {
  Mat33 K;
  SE3 T_c1_w, T_c2_w;
  std::vector<Vec3> points_w;
  std::vector<Vec2> px1, px2;
};

TwoViews two_views(std::mt19937& rng) {
  TwoViews v;
  v.K << 517.3, 0, 318.6, 0, 516.5, 255.3, 0, 0, 1;
  v.T_c1_w = SE3::identity();
  v.T_c2_w = SE3(Eigen::AngleAxisd(5.0 * M_PI / 180.0, Vec3(0.2, 1, 0.1).normalized()).toRotationMatrix(),
                 Vec3(-0.3, 0.02, 0.05));
  std::uniform_real_distribution<double> ux(-1.2, 1.2), uy(-0.9, 0.9), uz(2, 6);
  while (v.points_w.size() < 300) {
    const Vec3 p(ux(rng), uy(rng), uz(rng));
    const Vec3 p1 = v.T_c1_w * p, p2 = v.T_c2_w * p;
    const Vec3 q1 = v.K * p1, q2 = v.K * p2;
    const Vec2 a(q1.x() / q1.z(), q1.y() / q1.z()), b(q2.x() / q2.z(), q2.y() / q2.z());
    auto inside = [](const Vec2& x) { return x.x() > 5 && x.x() < 635 && x.y() > 5 && x.y() < 475; };
    if (!inside(a) || !inside(b) || p2.z() < 0.5) continue;
    v.points_w.push_back(p);
    v.px1.push_back(a);
    v.px2.push_back(b);
  }
  return v;
}

}  // namespace

// True pairs with 0.3 px noise; for 50 points the partner in image 2 is replaced by a look-alike
// descriptor 15 px off the epipolar line, which must not be matched.
TEST(EpipolarSearch, MatchesAlongEpipolarLinesOnly) {
  std::mt19937 rng(9);
  const TwoViews v = two_views(rng);
  std::normal_distribution<double> noise(0, 0.3);
  std::uniform_int_distribution<int> level(0, 3);
  const int n = static_cast<int>(v.points_w.size());
  const cv::Mat d1 = test::random_descriptors(n, rng);
  std::vector<cv::KeyPoint> k1, k2;
  std::vector<cv::Mat> rows2;
  const EpipolarGeometry g = epipolar_geometry(v.T_c1_w, v.T_c2_w, v.K);
  for (int i = 0; i < n; ++i) {
    const int l = level(rng);
    const float angle = static_cast<float>((i * 53) % 360);
    k1.push_back(test::keypoint(v.px1[static_cast<size_t>(i)].x(), v.px1[static_cast<size_t>(i)].y(), l, angle));
    Vec2 p2 = v.px2[static_cast<size_t>(i)] + Vec2(noise(rng), noise(rng));
    if (i < 50) {
      // Move along the line's normal: the line of x1 in image 2 is F12^T x1.
      const Vec3 line = g.F12.transpose() * Vec3(v.px1[static_cast<size_t>(i)].x(), v.px1[static_cast<size_t>(i)].y(), 1);
      p2 += 15.0 * Vec2(line.x(), line.y()).normalized();
    }
    k2.push_back(test::keypoint(p2.x(), p2.y(), l, angle - 5.0f));
    rows2.push_back(test::flip_bits(d1, i, 10, rng));
  }
  const FrameFeatures f1 = test::make_features(k1, d1), f2 = test::make_features(k2, stack(rows2));

  // The fundamental matrix is right: true correspondences lie on their lines.
  for (int i = 50; i < 60; ++i) {
    const Vec3 x1(v.px1[static_cast<size_t>(i)].x(), v.px1[static_cast<size_t>(i)].y(), 1);
    const Vec3 x2(v.px2[static_cast<size_t>(i)].x(), v.px2[static_cast<size_t>(i)].y(), 1);
    const Vec3 line = g.F12.transpose() * x1;
    EXPECT_LT(std::abs(line.dot(x2)) / line.head<2>().norm(), 1e-6);
  }
  ASSERT_TRUE(g.epipole2.has_value());

  for (const EpipolarGeometry& geometry : {g, epipolar_geometry(g.F12)}) {
    const auto matches = search_epipolar(f1, f2, geometry);
    int correct = 0;
    for (const Match& m : matches) {
      ASSERT_EQ(m.i1, m.i2) << "wrong pair";
      ASSERT_GE(m.i1, 50) << "matched a keypoint off its epipolar line";
      ++correct;
    }
    EXPECT_GE(correct, (n - 50) * 95 / 100);
  }
  // Epipoles agree between the two constructions.
  EXPECT_LT((*g.epipole2 - *epipolar_geometry(g.F12).epipole2).norm(), 1e-6);

  // Masks: keypoints of f1 that already have a map point are not searched.
  std::vector<uint8_t> usable1(f1.size(), 1);
  for (int i = 50; i < 150; ++i) usable1[static_cast<size_t>(i)] = 0;
  for (const Match& m : search_epipolar(f1, f2, g, {}, &usable1)) EXPECT_GE(m.i1, 150);
}

// Two look-alikes on the epipolar line (repeated texture along the motion): with nn_ratio the
// match is dropped; a duplicate of the best at the same place (another level) is no rival.
TEST(EpipolarSearch, RatioTestDropsLookAlikesOnTheLine) {
  std::mt19937 rng(17);
  // Image 2 translated along x: epipolar lines are horizontal (rows).
  Mat33 K;
  K << 500, 0, 320, 0, 500, 240, 0, 0, 1;
  const SE3 T1, T2(Mat33::Identity(), Vec3(-0.1, 0, 0));
  const EpipolarGeometry g = epipolar_geometry(T1, T2, K);
  const cv::Mat d1 = test::random_descriptors(1, rng);
  const cv::Mat near = test::flip_bits(d1, 0, 10, rng), rival = test::flip_bits(d1, 0, 11, rng);
  const FrameFeatures f1 = test::make_features({test::keypoint(300, 200, 0)}, d1);
  const FrameFeatures line2 =
      test::make_features({test::keypoint(260, 200, 0), test::keypoint(220, 200, 0)}, stack({near, rival}));
  EpipolarSearchOptions options;
  options.check_orientation = false;
  ASSERT_EQ(search_epipolar(f1, line2, g, options).size(), 1u) << "ORB-SLAM2: the closest on the line";
  options.nn_ratio = 0.9;
  EXPECT_TRUE(search_epipolar(f1, line2, g, options).empty());
  const FrameFeatures same_place =
      test::make_features({test::keypoint(260, 200, 0), test::keypoint(260.5, 200, 1)}, stack({near, rival}));
  const auto kept = search_epipolar(f1, same_place, g, options);
  ASSERT_EQ(kept.size(), 1u);
  EXPECT_EQ(kept[0].i2, 0);
}

// 200 true pairs spread over 20 groups; 30 partners sit in another group and must not be found.
TEST(GroupMatching, MatchesOnlyWithinTheSameGroup) {
  std::mt19937 rng(10);
  const int n = 200;
  const cv::Mat d1 = test::random_descriptors(n, rng);
  std::vector<cv::Mat> rows2;
  std::vector<cv::KeyPoint> k1, k2;
  FeatureGroups g1, g2;
  for (int i = 0; i < n; ++i) {
    k1.push_back(test::keypoint(3.0 * i, 100, 0, 10.0f));
    k2.push_back(test::keypoint(3.0 * i, 110, 0, 0.0f));
    rows2.push_back(test::flip_bits(d1, i, 12, rng));
    const uint32_t group = static_cast<uint32_t>(i % 20);
    g1[group].push_back(i);
    g2[i < 30 ? group + 100 : group].push_back(i);
  }
  const FrameFeatures f1 = test::make_features(k1, d1), f2 = test::make_features(k2, stack(rows2));
  const auto matches = match_by_groups(f1, g1, f2, g2);
  int correct = 0;
  for (const Match& m : matches) {
    ASSERT_EQ(m.i1, m.i2);
    ASSERT_GE(m.i1, 30) << "matched across groups";
    ++correct;
  }
  EXPECT_EQ(correct, n - 30);

  // The same groups steer the epipolar search (any geometry that accepts every pair).
  std::vector<uint8_t> usable2(f2.size(), 1);
  usable2[100] = 0;
  Mat33 F = Mat33::Zero();
  F(1, 2) = -1, F(2, 1) = 1;  // pure sideways motion: lines are horizontal... x1^T F x2 = y2 - y1
  EpipolarSearchOptions wide;
  wide.chi2 = 1e6;
  const auto guided = search_epipolar(f1, f2, epipolar_geometry(F), wide, nullptr, &usable2, &g1, &g2);
  for (const Match& m : guided) {
    EXPECT_EQ(m.i1, m.i2);
    EXPECT_GE(m.i1, 30);
    EXPECT_NE(m.i2, 100);
  }
  EXPECT_EQ(guided.size(), static_cast<size_t>(n - 31));
}
