#include <gtest/gtest.h>

#include <cmath>

#include "common/stats.h"

using namespace darkslam;

TEST(Stats, PercentileInterpolatesLikeNumpy) {
  const std::vector<double> v{4, 1, 3, 2};
  EXPECT_DOUBLE_EQ(median(v), 2.5);
  EXPECT_DOUBLE_EQ(percentile(v, 0), 1.0);
  EXPECT_DOUBLE_EQ(percentile(v, 100), 4.0);
  EXPECT_NEAR(percentile(v, 95), 3.85, 1e-12);  // numpy.percentile([1,2,3,4], 95)
}

TEST(Stats, SummaryOfKnownSample) {
  const Summary s = summarize({1, 2, 3, 4, 5});
  EXPECT_EQ(s.count, 5u);
  EXPECT_DOUBLE_EQ(s.mean, 3.0);
  EXPECT_DOUBLE_EQ(s.median, 3.0);
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 5.0);
  EXPECT_NEAR(s.std, std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(s.rmse, std::sqrt(11.0), 1e-12);
}

TEST(Stats, EmptySampleIsAllZero) {
  const Summary s = summarize({});
  EXPECT_EQ(s.count, 0u);
  EXPECT_EQ(s.mean, 0.0);
}
