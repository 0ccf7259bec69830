// Summary statistics of a sample (timings, errors).
#pragma once

#include <cstddef>
#include <vector>

namespace darkslam {

struct Summary {
  size_t count = 0;
  double mean = 0.0;
  double median = 0.0;
  double p95 = 0.0;
  double std = 0.0;  // population standard deviation (as numpy.std / evo)
  double min = 0.0;
  double max = 0.0;
  double rmse = 0.0;  // sqrt(mean(x^2))
};

// Percentile with linear interpolation between order statistics (numpy's default).
double percentile(std::vector<double> values, double p);
double median(std::vector<double> values);
// Summary of an empty sample has count 0 and all other fields 0.
Summary summarize(const std::vector<double>& values);

// Quantile q in [0, 1] of integer values given as a histogram (hist[k]: how many are k),
// interpolated as if value k spread uniformly over [k - 1/2, k + 1/2), or, for a histogram of
// absolute values (`absolute`), value 0 over [0, 1/2): continuous in the data where the order
// statistic of lattice values jumps. size - 1 when the histogram is empty.
template <typename Count>
double histogram_quantile(const Count* hist, size_t size, double q, bool absolute) {
  double count = 0;
  for (size_t k = 0; k < size; ++k) count += static_cast<double>(hist[k]);
  const double target = q * count;
  double below = 0;
  for (size_t k = 0; k < size; ++k) {
    const double h = static_cast<double>(hist[k]);
    if (h > 0 && below + h >= target) {
      const bool first_half = absolute && k == 0;
      const double lo = first_half ? 0.0 : static_cast<double>(k) - 0.5;
      const double v = lo + (first_half ? 0.5 : 1.0) * (target - below) / h;
      return v > 0 ? v : 0.0;
    }
    below += h;
  }
  return static_cast<double>(size) - 1;
}

}  // namespace darkslam
