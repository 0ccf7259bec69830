// Turns a well-lit sequence into a low-light one: each frame's 8-bit values are decoded from
// sRGB to linear light, optionally blurred over a longer exposure (motion_blur.h), scaled by
// the exposure factor to photo-electrons (linear 1.0 at exposure 1 fills the well) and passed
// through the sensor model (sensor_model.h). Timestamps, ground truth and calibration files
// are carried over unchanged by io::DatasetWriter.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include <opencv2/core/mat.hpp>

#include "io/dataset.h"
#include "sim/motion_blur.h"
#include "sim/sensor_model.h"

namespace darkslam::sim {

struct SimulateOptions {
  double exposure = 1.0;  // [-] light collected relative to the source frames
  SensorParams sensor;    // exposure_time_s 0: the first frame interval of the sequence
  uint64_t seed = 1;      // as ../shared/tools/make-dark-benchmark
  bool motion_blur = false;
  BlurSource blur_source = BlurSource::Auto;
  int blur_samples = 0;   // 0: enough for sub-images at most 0.5 px apart (at most 64)
  bool progress = true;

  void validate() const;
  std::string describe() const;
};

struct SimulateReport {
  size_t frames = 0;
  double mean_dn = 0.0;  // over all output pixels
  double exposure_time_s = 0.0;
  std::string blur;      // "off", "poses" or "flow"
  size_t blur_samples_max = 0;
};

// The linear-light image [0, 1] (CV_32FC1) of an 8-bit gray image.
cv::Mat linearize(const cv::Mat& gray_u8);

// Reads `source` to the end and writes the simulated sequence into `out_dir`.
SimulateReport simulate_dataset(io::Dataset& source, const std::filesystem::path& out_dir,
                                const SimulateOptions& options);

}  // namespace darkslam::sim
