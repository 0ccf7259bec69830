#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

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

TEST(Stats, HistogramQuantileInterpolatesWithinTheValue) {
  // Values 0, 1, 1, 2, 2, 2, 3: the median falls 1/3 of the way into value 2's [1.5, 2.5).
  const std::vector<uint32_t> hist{1, 2, 3, 1};
  EXPECT_NEAR(darkslam::histogram_quantile(hist.data(), hist.size(), 0.5, false), 1.5 + 0.5 / 3.0, 1e-12);
  // Absolute values: value 0 covers [0, 1/2); half of 2 samples at 0 gives 0.25.
  const std::vector<uint64_t> abs_hist{2, 0, 2};
  EXPECT_NEAR(darkslam::histogram_quantile(abs_hist.data(), abs_hist.size(), 0.25, true), 0.25, 1e-12);
  EXPECT_NEAR(darkslam::histogram_quantile(abs_hist.data(), abs_hist.size(), 1.0, true), 2.5, 1e-12);
  // Never below 0, and the last value for an empty histogram.
  EXPECT_DOUBLE_EQ(darkslam::histogram_quantile(hist.data(), hist.size(), 0.0, false), 0.0);
  const std::vector<uint32_t> empty(4, 0);
  EXPECT_DOUBLE_EQ(darkslam::histogram_quantile(empty.data(), empty.size(), 0.5, false), 3.0);
}
