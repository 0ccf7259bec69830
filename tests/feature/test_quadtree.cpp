#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

#include "feature/quadtree.h"

using namespace darkslam::feature;

namespace {
std::vector<cv::KeyPoint> random_corners(int n, cv::Rect2f area, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> ux(area.x, area.x + area.width), uy(area.y, area.y + area.height),
      ur(7, 100);
  std::vector<cv::KeyPoint> out;
  for (int i = 0; i < n; ++i) out.emplace_back(cv::Point2f(ux(rng), uy(rng)), 7.f, -1.f, ur(rng));
  return out;
}
}  // namespace

TEST(Quadtree, KeepsAllWhenFewerThanTarget) {
  QuadtreeDistributor q;
  const auto corners = random_corners(50, {0, 0, 600, 400}, 1);
  std::vector<int> selected;
  q.distribute(corners, {0, 0, 600, 400}, 100, selected);
  EXPECT_EQ(selected.size(), 50u);
  q.distribute({}, {0, 0, 600, 400}, 100, selected);
  EXPECT_TRUE(selected.empty());
}

TEST(Quadtree, SpreadsADenseClusterAndKeepsTheStrongest) {
  // 2000 corners in a 60x60 patch plus 200 spread over the rest; 150 wanted.
  auto corners = random_corners(2000, {10, 10, 60, 60}, 2);
  const auto spread = random_corners(200, {0, 0, 600, 400}, 3);
  corners.insert(corners.end(), spread.begin(), spread.end());
  QuadtreeDistributor q;
  std::vector<int> selected;
  q.distribute(corners, {0, 0, 600, 400}, 150, selected);
  ASSERT_EQ(selected.size(), 150u);
  EXPECT_EQ(std::set<int>(selected.begin(), selected.end()).size(), 150u) << "no corner twice";
  const auto in_cluster = std::count_if(selected.begin(), selected.end(), [&](int i) {
    return corners[i].pt.x < 70 && corners[i].pt.y < 70;
  });
  // The cluster covers 1.5% of the area; a response ranking would take ~all 150 from it.
  EXPECT_LT(in_cluster, 40);
  // The globally strongest corner always survives (it wins its node).
  const int strongest = static_cast<int>(std::max_element(corners.begin(), corners.end(), [](const auto& a, const auto& b) {
                                           return a.response < b.response;
                                         }) - corners.begin());
  EXPECT_NE(std::find(selected.begin(), selected.end(), strongest), selected.end());
}

TEST(Quadtree, ReachesTheTargetOnUniformCorners) {
  const auto corners = random_corners(5000, {19, 19, 602, 442}, 4);
  QuadtreeDistributor q;
  std::vector<int> selected;
  for (int target : {1, 7, 323, 1000}) {
    q.distribute(corners, {19, 19, 602, 442}, target, selected);
    EXPECT_EQ(static_cast<int>(selected.size()), target);
  }
}
