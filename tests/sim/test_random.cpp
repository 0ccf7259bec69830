#include <gtest/gtest.h>

#include <cmath>

#include "sim/random.h"

using namespace darkslam::sim;

namespace {

struct Moments {
  double mean = 0, variance = 0;
};

Moments poisson_moments(double mean, int n, uint64_t seed) {
  Rng rng(seed, Stream::ShotNoise, 7, 9);
  double sum = 0, sum2 = 0;
  for (int i = 0; i < n; ++i) {
    const double k = static_cast<double>(rng.poisson(mean));
    sum += k;
    sum2 += k * k;
  }
  Moments m;
  m.mean = sum / n;
  m.variance = sum2 / n - m.mean * m.mean;
  return m;
}

}  // namespace

class PoissonSampler : public ::testing::TestWithParam<double> {};

// Mean and variance of a Poisson variable are both its mean, on both sides of the switch
// between inversion (< 10) and PTRS.
TEST_P(PoissonSampler, MeanAndVarianceEqualTheMean) {
  const double mean = GetParam();
  const int n = 400000;
  const Moments m = poisson_moments(mean, n, 3);
  // Five standard errors of the sample mean and (roughly) of the sample variance.
  const double se_mean = std::sqrt(mean / n);
  const double se_var = std::sqrt((2 * mean * mean + mean) / n);
  EXPECT_NEAR(m.mean, mean, 5 * se_mean);
  EXPECT_NEAR(m.variance, mean, 5 * se_var);
}

INSTANTIATE_TEST_SUITE_P(Means, PoissonSampler, ::testing::Values(0.3, 4.0, 9.99, 10.0, 37.5, 1200.0, 9000.0));

TEST(PoissonSampler, ProbabilityOfZeroAndOneMatchTheDistribution) {
  // P(0) = e^-2, P(1) = 2 e^-2 for mean 2; and for mean 12 (PTRS) P(12) = 12^12 e^-12 / 12!.
  Rng rng(5, Stream::ShotNoise);
  const int n = 400000;
  int zeros = 0, ones = 0;
  for (int i = 0; i < n; ++i) {
    const auto k = rng.poisson(2.0);
    zeros += k == 0;
    ones += k == 1;
  }
  EXPECT_NEAR(zeros / double(n), std::exp(-2.0), 0.003);
  EXPECT_NEAR(ones / double(n), 2 * std::exp(-2.0), 0.003);
  int twelves = 0;
  for (int i = 0; i < n; ++i) twelves += rng.poisson(12.0) == 12;
  const double p12 = std::exp(12 * std::log(12.0) - 12.0 - std::lgamma(13.0));
  EXPECT_NEAR(twelves / double(n), p12, 0.003);
}

TEST(NormalSampler, HasZeroMeanAndUnitVariance) {
  Rng rng(11, Stream::ReadNoise);
  const int n = 400000;
  double sum = 0, sum2 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = rng.normal();
    sum += x;
    sum2 += x * x;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sum2 / n, 1.0, 0.01);
}

TEST(Rng, StreamsAreReproducibleAndDistinct) {
  Rng a(1, Stream::ShotNoise, 3, 4), b(1, Stream::ShotNoise, 3, 4), c(1, Stream::ShotNoise, 3, 5),
      d(1, Stream::ReadNoise, 3, 4), e(2, Stream::ShotNoise, 3, 4);
  const uint64_t first = a.next_u64();
  EXPECT_EQ(first, b.next_u64());
  EXPECT_NE(first, c.next_u64());
  EXPECT_NE(first, d.next_u64());
  EXPECT_NE(first, e.next_u64());
}
