#include <gtest/gtest.h>

#include "place/bow.h"

using namespace darkslam::place;

TEST(BowVector, SumsEqualWordsSortsDropsZerosAndNormalizes) {
  const BowVector v = BowVector::from_contributions({{7, 1.0}, {2, 0.5}, {7, 1.0}, {4, 0.0}, {2, 0.5}});
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v.entries()[0].word, 2u);
  EXPECT_EQ(v.entries()[1].word, 7u);
  EXPECT_DOUBLE_EQ(v.weight(2), 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(v.weight(7), 2.0 / 3.0);
  EXPECT_EQ(v.weight(4), 0.0);
  EXPECT_EQ(v.weight(100), 0.0);
  EXPECT_TRUE(BowVector::from_contributions({}).empty());
  EXPECT_TRUE(BowVector::from_contributions({{3, 0.0}}).empty());
}

TEST(L1Score, IsOneForEqualZeroForDisjointAndHalfTheL1DistanceOtherwise) {
  const BowVector a = BowVector::from_contributions({{1, 1}, {2, 1}});
  const BowVector b = BowVector::from_contributions({{2, 1}, {3, 1}});
  const BowVector c = BowVector::from_contributions({{4, 1}});
  EXPECT_NEAR(l1_score(a, a), 1.0, 1e-12);
  EXPECT_NEAR(l1_score(a, b), 0.5, 1e-12);  // 1 - |a - b|_1 / 2 = 1 - (0.5 + 0 + 0.5) / 2
  EXPECT_DOUBLE_EQ(l1_score(a, b), l1_score(b, a));
  EXPECT_EQ(l1_score(a, c), 0.0);
  EXPECT_EQ(l1_score(a, BowVector{}), 0.0);
  // Unequal weights: 1 - (|0.75 - 0.25| + 0.25 + 0.75) / 2 = 0.25.
  const BowVector d = BowVector::from_contributions({{1, 3}, {2, 1}});
  const BowVector e = BowVector::from_contributions({{1, 1}, {5, 3}});
  EXPECT_NEAR(l1_score(d, e), 0.25, 1e-12);
}
