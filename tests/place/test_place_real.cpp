// Place recognition on real frames of tum_fr1_rpy with the shipped vocabulary.
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>

#include <cstdio>

#include "feature/matcher.h"
#include "place/keyframe_database.h"
#include "place/vocabulary.h"
#include "place_test_data.h"
#include "support/test_support.h"

using namespace darkslam;
using namespace darkslam::place;

namespace {

const Vocabulary& shipped() {
  static const Vocabulary v = Vocabulary::load(test::shipped_vocabulary());
  return v;
}

BowVector bow_of(size_t frame) { return shipped().transform(test::rpy_features(frame).descriptors); }

}  // namespace

// A frame scores 1 with itself, and clearly higher with its neighbour (1/30 s later) than with
// a frame 10 s away, where the camera looks elsewhere. (The shipped vocabulary is not trained on
// fr1_rpy: at frame 560 the neighbour scores 1.57 times the distant frame, at frame 200 1.92;
// the earlier vocabulary, trained on these frames, gave more than 2 on all four.)
TEST(PlaceRecognition, NeighbouringFramesScoreHigherThanDistantOnes) {
  DARKSLAM_REQUIRE_SHARED();
  for (size_t frame : {40, 200, 380, 560}) {
    const BowVector a = bow_of(frame), next = bow_of(frame + 1), far = bow_of((frame + 300) % 723);
    ASSERT_GT(a.size(), 300u);
    EXPECT_NEAR(shipped().score(a, a), 1.0, 1e-9);
    const double near_score = shipped().score(a, next), far_score = shipped().score(a, far);
    EXPECT_GT(near_score, 1.4 * far_score) << "frame " << frame;
  }
}

// Keyframes every 20th frame. A frame just after a keyframe finds that keyframe among its first
// three candidates, and first for most; a frame 7 frames later finds the keyframe it shares the
// most brute-force descriptor matches with (the camera sweeps back and forth over the same
// desk, so that is not always the nearest one in time) among its first five candidates for most
// queries. With the shipped vocabulary (trained on other images, not on fr1_rpy): 8 of 12 first
// for the neighbours; the fuller ranking check is in docs/benchmarks.md ("Vocabulary").
TEST(PlaceRecognition, DatabaseReturnsTheRightKeyframeFirst) {
  DARKSLAM_REQUIRE_SHARED();
  KeyframeDatabase db(shipped().n_words());
  std::vector<size_t> keyframes;
  for (size_t f = 0; f < 720; f += 20) {
    db.add(f, bow_of(f));
    keyframes.push_back(f);
  }
  int neighbour_first = 0, neighbour_top3 = 0, neighbours = 0;
  for (size_t f = 0; f < 720; f += 60) {
    const auto result = db.query(bow_of(f + 1), 3);
    ASSERT_FALSE(result.empty());
    neighbour_first += result[0].id == f;
    for (const auto& c : result) neighbour_top3 += c.id == f;
    ++neighbours;
  }
  std::printf("neighbour keyframe first for %d of %d, in the top 3 for %d\n", neighbour_first, neighbours,
              neighbour_top3);
  EXPECT_GE(neighbour_top3, neighbours - 1);
  EXPECT_GE(neighbour_first, neighbours / 2);
  int first = 0, top5 = 0, queries = 0;
  for (size_t q = 7; q < 720; q += 60) {
    size_t best = 0, best_matches = 0;
    for (size_t k : keyframes) {
      const size_t m =
          feature::match_brute_force(test::rpy_features(q).descriptors, test::rpy_features(k).descriptors, 0.8, true, 60)
              .size();
      if (m > best_matches) best_matches = m, best = k;
    }
    const auto result = db.query(bow_of(q), 5);
    ASSERT_EQ(result.size(), 5u);
    first += result[0].id == best ? 1 : 0;
    for (const auto& c : result) top5 += c.id == best;
    ++queries;
  }
  std::printf("most-matched keyframe first for %d of %d, in the top 5 for %d\n", first, queries, top5);
  EXPECT_GE(top5, queries * 3 / 4) << top5 << " of " << queries;
  EXPECT_GE(first, queries / 2) << first << " of " << queries;
}

// Feature vectors at depth 2 (ORB-SLAM2's level) are groups match_by_groups takes: on two
// neighbouring frames most of its matches agree with one fundamental matrix.
TEST(PlaceRecognition, FeatureVectorsGiveGeometricallyConsistentMatches) {
  DARKSLAM_REQUIRE_SHARED();
  const auto f1 = test::rpy_features(300), f2 = test::rpy_features(302);
  BowVector b1, b2;
  feature::FeatureGroups g1, g2;
  const int levels_up = shipped().depth() - 2;
  shipped().transform(f1.descriptors, levels_up, b1, g1);
  shipped().transform(f2.descriptors, levels_up, b2, g2);
  EXPECT_GT(g1.size(), 20u);
  // Groups are levels_up above each word, as DBoW2's: at depth 2 for a word at full depth,
  // higher for the words a sparse branch ends early (the shipped tree has some at depth 4).
  for (const auto& [node, indices] : g1) EXPECT_LE(shipped().node_depth(node), 2);
  feature::GroupMatchOptions o;
  o.nn_ratio = 0.75;
  const auto matches = feature::match_by_groups(f1, g1, f2, g2, o);
  ASSERT_GT(matches.size(), 100u);
  std::vector<cv::Point2f> p1, p2;
  for (const auto& m : matches) {
    const Vec2& u1 = f1.undistorted_px[static_cast<size_t>(m.i1)];
    const Vec2& u2 = f2.undistorted_px[static_cast<size_t>(m.i2)];
    p1.emplace_back(static_cast<float>(u1.x()), static_cast<float>(u1.y()));
    p2.emplace_back(static_cast<float>(u2.x()), static_cast<float>(u2.y()));
  }
  cv::setRNGSeed(7);
  std::vector<uchar> inlier;
  cv::findFundamentalMat(p1, p2, cv::FM_RANSAC, 1.5, 0.999, inlier);
  const double ratio = static_cast<double>(cv::countNonZero(inlier)) / static_cast<double>(matches.size());
  EXPECT_GT(ratio, 0.8) << cv::countNonZero(inlier) << " of " << matches.size() << " matches agree";
}
