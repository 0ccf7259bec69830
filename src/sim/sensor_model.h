// Physical model of a low-light image sensor: from the mean number of photo-electrons a pixel
// collects during one exposure to the 8-bit value the camera delivers.
//
//   signal  = photo-electrons * (1 + PRNU(x)) + dark current * exposure time + DSNU(x)   [e-]
//   charge  = min(Poisson(signal), full well)                                              [e-]
//   voltage = charge + Normal(0, read noise) + row offset(y, frame)                       [e-]
//   DN      = clip(round(voltage * g / K0), 0, 255),  g = 10^(gain_dB / 20), K0 = full well / 255
//   output  = round(255 * (DN / 255)^(1 / gamma))   (gamma 1: linear, as the reference)
//
// With the defaults this is the reference model of ../shared/tools/lowlight_sim.py (full well
// 10 000 e- at DN 255, read noise 3 e-, gain 0 dB so K = 39.2 e-/DN, linear 8-bit output) plus
// the effects it lacks, all off by default. Fixed-pattern maps (DSNU, PRNU) depend only on the
// seed and the image size; every other random draw only on (seed, frame index, row), so a
// frame's result does not depend on threads or on the other frames.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

namespace darkslam::sim {

struct SensorParams {
  double full_well_e = 10000.0;      // [e-] well capacity; reads DN 255 at 0 dB gain
  double read_noise_e = 3.0;         // [e- rms] Gaussian read noise, per pixel and frame
  double gain_db = 0.0;              // [dB] analog gain before the ADC (20 log10 of the ratio)
  double dark_current_e_per_s = 0.0; // [e-/s] mean dark current of a pixel
  double exposure_time_s = 0.0;      // [s] integration time (for the dark current)
  double dsnu_e = 0.0;               // [e- rms] dark signal non-uniformity: fixed per-pixel offset
  double prnu = 0.0;                 // [fraction rms] photo-response non-uniformity: fixed per-pixel gain
  double row_noise_e = 0.0;          // [e- rms] offset shared by a whole row, new every frame
  double gamma = 1.0;                // [-] output encoding exponent; 1 = linear
  bool noise = true;                 // false: no shot/read/row noise (expected values only)

  // K: electrons per DN at this gain.
  double electrons_per_dn() const;
  // Error naming the parameter and its unit when a value is out of range.
  void validate() const;
  // One line per value, for the start-up echo.
  std::string describe() const;
};

// A benchmark level of ../shared/README.md ("The benchmark levels").
struct SensorPreset {
  std::string name;
  double exposure = 1.0;  // [-] light relative to the source's exposure
  SensorParams sensor;
};
// shaded 0.45, semidark 0.25, dark 0.12, extreme 0.05 (full well 10 000 e-, read noise 3 e-,
// gain 0 dB, linear output).
const std::vector<SensorPreset>& sensor_presets();
// Error listing the known names for an unknown one.
const SensorPreset& sensor_preset(const std::string& name);

// sRGB (IEC 61966-2-1) decoding of an 8-bit value to linear [0, 1].
double srgb_to_linear(double value_u8);

class SensorModel {
 public:
  // `size`: the image size (the fixed-pattern maps are drawn for it).
  SensorModel(const SensorParams& params, uint64_t seed, cv::Size size);

  // `signal_e`: CV_32FC1 mean photo-electrons per pixel for this exposure (already including
  // the exposure factor). Returns the 8-bit image. Error if the size differs from the model's.
  cv::Mat expose(const cv::Mat& signal_e, uint64_t frame_index) const;

  const SensorParams& params() const { return params_; }
  cv::Size size() const { return size_; }

 private:
  SensorParams params_;
  uint64_t seed_;
  cv::Size size_;
  cv::Mat dsnu_e_;     // CV_32F, empty when off
  cv::Mat prnu_gain_;  // CV_32F, 1 + PRNU(x); empty when off
  uint8_t output_lut_[256];
};

}  // namespace darkslam::sim
