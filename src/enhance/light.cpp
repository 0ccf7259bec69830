#include "enhance/light.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "common/error.h"
#include "common/stats.h"

namespace darkslam::enhance {

namespace {

constexpr int kBins = 64;         // brightness bins, uniform in sqrt(mean): 4 sqrt(mu)
constexpr int kMaxAbs = 1024;     // |N * I| histogram size; larger values count in the last slot
constexpr double kMadToSigma = 1.0 / 0.6744897501960817;  // Gaussian: sigma = median|x| / 0.6745
constexpr double kMinBinDn = 2.0;    // below: the noise is clipped at 0
constexpr double kMaxBinDn = 240.0;  // above: clipped at 255

struct BinFit {
  double mean = 0, var = 0, weight = 0;
};

// Weighted least squares var = shot * mean + floor, both kept non-negative.
NoiseModel fit_model(const std::vector<BinFit>& bins) {
  double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const BinFit& b : bins) {
    sw += b.weight, sx += b.weight * b.mean, sy += b.weight * b.var;
    sxx += b.weight * b.mean * b.mean, sxy += b.weight * b.mean * b.var;
  }
  NoiseModel m;
  const double det = sw * sxx - sx * sx;
  if (bins.size() >= 2 && det > 1e-12 * sw * sxx) {
    m.shot = (sw * sxy - sx * sy) / det;
    m.floor = (sy - m.shot * sx) / sw;
  }
  if (bins.size() < 2 || det <= 1e-12 * sw * sxx || m.shot < 0) {
    m.shot = 0;
    m.floor = sy / sw;
  } else if (m.floor < 0) {
    m.floor = 0;
    m.shot = sxy / sxx;
  }
  return m;
}

}  // namespace

double NoiseModel::sigma_at(double dn) const { return std::sqrt(std::max(0.0, shot * std::max(0.0, dn) + floor)); }

LightEstimate estimate_light(const cv::Mat& gray, int step) {
  if (gray.empty() || gray.type() != CV_8UC1) fail("light estimate: expected an 8-bit gray image (CV_8UC1)");
  if (gray.rows < 8 || gray.cols < 8) fail("light estimate: image {}x{} is smaller than 8x8", gray.cols, gray.rows);
  if (step < 1) fail("light estimate: sampling step {} (expected at least 1)", step);

  // Brightness bin of a 3x3 sum (0..2295), uniform in sqrt(mean).
  static const std::vector<uint8_t> bin_of_sum = [] {
    std::vector<uint8_t> lut(9 * 255 + 1);
    for (size_t s = 0; s < lut.size(); ++s) {
      lut[s] = static_cast<uint8_t>(std::min(kBins - 1, static_cast<int>(4.0 * std::sqrt(s / 9.0))));
    }
    return lut;
  }();
  std::array<uint64_t, 256> hist{};
  thread_local std::vector<uint32_t> abs_hist;  // 256 KB: kept between calls
  abs_hist.assign(static_cast<size_t>(kBins) * kMaxAbs, 0);
  std::array<uint64_t, kBins> bin_count{}, bin_sum{};
  uint64_t n = 0, sum = 0;
  for (int y = 1; y + 1 < gray.rows; y += step) {
    const uint8_t* p0 = gray.ptr<uint8_t>(y - 1);
    const uint8_t* p1 = gray.ptr<uint8_t>(y);
    const uint8_t* p2 = gray.ptr<uint8_t>(y + 1);
    for (int x = 1; x + 1 < gray.cols; x += step) {
      const int corners = p0[x - 1] + p0[x + 1] + p2[x - 1] + p2[x + 1];
      const int edges = p0[x] + p2[x] + p1[x - 1] + p1[x + 1];
      const int centre = p1[x];
      const int conv = corners - 2 * edges + 4 * centre;
      const int s = corners + edges + centre;
      const int b = bin_of_sum[static_cast<size_t>(s)];
      ++abs_hist[static_cast<size_t>(b) * kMaxAbs + std::min(kMaxAbs - 1, std::abs(conv))];
      ++bin_count[b];
      bin_sum[b] += static_cast<uint64_t>(s);
      ++hist[centre];
      sum += static_cast<uint64_t>(centre);
      ++n;
    }
  }

  LightEstimate e;
  e.mean_dn = static_cast<double>(sum) / static_cast<double>(n);
  e.median_dn = histogram_quantile(hist.data(), hist.size(), 0.5, false);
  e.white_dn = histogram_quantile(hist.data(), hist.size(), 0.995, false);

  // A bin needs enough pixels for its median to mean something; 0.2% of the samples, at least 30.
  const uint64_t min_count = std::max<uint64_t>(30, n / 500);
  std::vector<BinFit> fits;
  std::vector<uint32_t> pooled(kMaxAbs, 0);
  for (int b = 0; b < kBins; ++b) {
    const uint32_t* h = &abs_hist[static_cast<size_t>(b) * kMaxAbs];
    for (int k = 0; k < kMaxAbs; ++k) pooled[k] += h[k];
    if (bin_count[b] < min_count) continue;
    const double mean = static_cast<double>(bin_sum[b]) / (9.0 * static_cast<double>(bin_count[b]));
    if (mean < kMinBinDn || mean > kMaxBinDn) continue;
    const double sigma = histogram_quantile(h, kMaxAbs, 0.5, true) * kMadToSigma / 6.0;
    const double var = std::max(sigma * sigma, 1e-6);
    // The variance of a variance estimate grows as var^2 / n.
    fits.push_back({mean, var, static_cast<double>(bin_count[b]) / (var * var)});
  }
  e.noise_bins = static_cast<int>(fits.size());
  if (fits.empty()) {
    // Too dark (or too uniform) for bins: one variance over every pixel.
    const double sigma = histogram_quantile(pooled.data(), kMaxAbs, 0.5, true) * kMadToSigma / 6.0;
    e.noise.floor = sigma * sigma;
  } else {
    e.noise = fit_model(fits);
  }
  e.noise_dn = e.noise.sigma_at(e.mean_dn);
  return e;
}

}  // namespace darkslam::enhance
