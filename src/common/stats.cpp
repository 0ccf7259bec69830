#include "common/stats.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace darkslam {

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const double pos = std::clamp(p, 0.0, 100.0) / 100.0 * static_cast<double>(values.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, values.size() - 1);
  const double frac = pos - static_cast<double>(lo);
  return values[lo] + (values[hi] - values[lo]) * frac;
}

double median(std::vector<double> values) { return percentile(std::move(values), 50.0); }

Summary summarize(const std::vector<double>& values) {
  Summary s;
  s.count = values.size();
  if (values.empty()) return s;
  const double n = static_cast<double>(values.size());
  s.mean = std::accumulate(values.begin(), values.end(), 0.0) / n;
  double sq = 0.0, var = 0.0;
  for (double v : values) {
    sq += v * v;
    var += (v - s.mean) * (v - s.mean);
  }
  s.rmse = std::sqrt(sq / n);
  s.std = std::sqrt(var / n);
  const auto [mn, mx] = std::minmax_element(values.begin(), values.end());
  s.min = *mn;
  s.max = *mx;
  s.median = percentile(values, 50.0);
  s.p95 = percentile(values, 95.0);
  return s;
}

}  // namespace darkslam
