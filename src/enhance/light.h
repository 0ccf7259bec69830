// What one frame's light is like, measured from the frame alone: its exposure (robust
// brightness statistics) and its noise, as the signal-dependent model of a photon-counting
// sensor,
//   var(DN | signal mu) = shot * mu + floor        [DN^2]
// (Poisson shot noise scaled by the camera gain, shot = 1 / K for K electrons per DN, plus read
// noise and quantization in `floor`; the model of ../shared/README.md "The benchmark levels").
//
// Noise is measured with Immerkaer's operator (CVIU 1996): r = (N * I) / 6 with
// N = [1 -2 1; -2 4 -2; 1 -2 1], which cancels the image wherever it is locally linear and
// leaves var(r) = var(noise) for white noise. Pixels are binned by their local mean; in each
// bin the variance is the median of r^2 / 0.4549 (the median of chi^2 with one degree of
// freedom), so texture and edges, a minority in a bin, do not inflate it; a weighted
// least-squares line through the bins gives (shot, floor).
#pragma once

#include <opencv2/core/mat.hpp>

namespace darkslam::enhance {

struct NoiseModel {
  double shot = 0;   // [DN^2 per DN of signal]; 1 / K for a linear sensor
  double floor = 0;  // [DN^2] at zero signal: read noise and quantization (1/12)
  // Noise standard deviation [DN] at a signal of `dn`.
  double sigma_at(double dn) const;
};

struct LightEstimate {
  double mean_dn = 0;    // mean brightness
  double median_dn = 0;  // interpolated within the histogram bin (continuous in the image)
  double white_dn = 0;   // 99.5th percentile: the bright end of the scene, past a few highlights
  NoiseModel noise;
  double noise_dn = 0;   // noise.sigma_at(mean_dn)
  int noise_bins = 0;    // brightness bins the noise model was fitted to (0: too little data)
};

// `gray`: CV_8UC1, at least 8x8. `step`: every step-th row and column is sampled (1: all).
LightEstimate estimate_light(const cv::Mat& gray, int step = 2);

}  // namespace darkslam::enhance
