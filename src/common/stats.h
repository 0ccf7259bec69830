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

}  // namespace darkslam
