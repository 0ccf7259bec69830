#include "sim/sensor_model.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "sim/random.h"

namespace darkslam::sim {

double SensorParams::electrons_per_dn() const { return full_well_e / 255.0 / std::pow(10.0, gain_db / 20.0); }

void SensorParams::validate() const {
  auto check = [](bool ok, const char* what) {
    if (!ok) throw Error(what);
  };
  check(std::isfinite(full_well_e) && full_well_e > 0, "full well must be > 0 e-");
  check(std::isfinite(read_noise_e) && read_noise_e >= 0, "read noise must be >= 0 e- rms");
  check(std::isfinite(gain_db) && gain_db >= 0 && gain_db <= 48, "analog gain must be within 0..48 dB");
  check(std::isfinite(dark_current_e_per_s) && dark_current_e_per_s >= 0, "dark current must be >= 0 e-/s");
  check(std::isfinite(exposure_time_s) && exposure_time_s >= 0, "exposure time must be >= 0 s");
  check(std::isfinite(dsnu_e) && dsnu_e >= 0, "DSNU must be >= 0 e- rms");
  check(std::isfinite(prnu) && prnu >= 0 && prnu < 1, "PRNU must be within 0..1 (fraction rms)");
  check(std::isfinite(row_noise_e) && row_noise_e >= 0, "row noise must be >= 0 e- rms");
  check(std::isfinite(gamma) && gamma >= 0.1 && gamma <= 10, "output gamma must be within 0.1..10");
}

std::string SensorParams::describe() const {
  return fmt::format(
      "full well {} e-, read noise {} e- rms, gain {} dB (K = {:.2f} e-/DN), dark current {} e-/s over {} s, "
      "DSNU {} e- rms, PRNU {}, row noise {} e- rms, output gamma {}{}",
      full_well_e, read_noise_e, gain_db, electrons_per_dn(), dark_current_e_per_s, exposure_time_s, dsnu_e, prnu,
      row_noise_e, gamma, noise ? "" : ", noise off");
}

const std::vector<SensorPreset>& sensor_presets() {
  static const std::vector<SensorPreset> presets = {
      {"shaded", 0.45, {}}, {"semidark", 0.25, {}}, {"dark", 0.12, {}}, {"extreme", 0.05, {}}};
  return presets;
}

const SensorPreset& sensor_preset(const std::string& name) {
  for (const auto& p : sensor_presets())
    if (p.name == name) return p;
  fail("unknown preset '{}' (expected shaded, semidark, dark or extreme)", name);
}

double srgb_to_linear(double value_u8) {
  const double x = value_u8 / 255.0;
  return x <= 0.04045 ? x / 12.92 : std::pow((x + 0.055) / 1.055, 2.4);
}

SensorModel::SensorModel(const SensorParams& params, uint64_t seed, cv::Size size)
    : params_(params), seed_(seed), size_(size) {
  params_.validate();
  if (size.empty()) fail("sensor model needs a non-empty image size");
  if (params_.dsnu_e > 0) {
    dsnu_e_.create(size, CV_32F);
    for (int y = 0; y < size.height; ++y) {
      Rng rng(seed_, Stream::Dsnu, static_cast<uint64_t>(y));
      auto* row = dsnu_e_.ptr<float>(y);
      for (int x = 0; x < size.width; ++x) row[x] = static_cast<float>(params_.dsnu_e * rng.normal());
    }
  }
  if (params_.prnu > 0) {
    prnu_gain_.create(size, CV_32F);
    for (int y = 0; y < size.height; ++y) {
      Rng rng(seed_, Stream::Prnu, static_cast<uint64_t>(y));
      auto* row = prnu_gain_.ptr<float>(y);
      for (int x = 0; x < size.width; ++x) row[x] = static_cast<float>(std::max(0.0, 1.0 + params_.prnu * rng.normal()));
    }
  }
  for (int dn = 0; dn < 256; ++dn) {
    const double v = 255.0 * std::pow(dn / 255.0, 1.0 / params_.gamma);
    output_lut_[dn] = static_cast<uint8_t>(std::clamp(std::nearbyint(v), 0.0, 255.0));
  }
}

cv::Mat SensorModel::expose(const cv::Mat& signal_e, uint64_t frame_index) const {
  if (signal_e.type() != CV_32FC1) fail("sensor model input must be CV_32FC1 electrons");
  if (signal_e.size() != size_) {
    fail("frame {} is {}x{}, but the sensor model was set up for {}x{}", frame_index, signal_e.cols, signal_e.rows,
         size_.width, size_.height);
  }
  cv::Mat out(size_, CV_8UC1);
  const double dark_e = params_.dark_current_e_per_s * params_.exposure_time_s;
  const double dn_per_e = 1.0 / params_.electrons_per_dn();
  const double full_well = params_.full_well_e;
  tbb::parallel_for(0, size_.height, [&](int y) {
    const auto* in = signal_e.ptr<float>(y);
    const auto* dsnu = dsnu_e_.empty() ? nullptr : dsnu_e_.ptr<float>(y);
    const auto* prnu = prnu_gain_.empty() ? nullptr : prnu_gain_.ptr<float>(y);
    auto* dst = out.ptr<uint8_t>(y);
    Rng rng(seed_, Stream::ShotNoise, frame_index, static_cast<uint64_t>(y));
    double row_offset_e = 0.0;
    if (params_.noise && params_.row_noise_e > 0) {
      row_offset_e = params_.row_noise_e * Rng(seed_, Stream::RowNoise, frame_index, static_cast<uint64_t>(y)).normal();
    }
    for (int x = 0; x < size_.width; ++x) {
      double signal = static_cast<double>(in[x]);
      if (prnu) signal *= prnu[x];
      signal += dark_e;
      if (dsnu) signal += dsnu[x];
      signal = std::max(0.0, signal);
      double charge;
      if (params_.noise) {
        charge = std::min(static_cast<double>(rng.poisson(signal)), full_well);
        if (params_.read_noise_e > 0) charge += params_.read_noise_e * rng.normal();
        charge += row_offset_e;
      } else {
        charge = std::min(signal, full_well);
      }
      // Round half to even, as numpy's round in the reference.
      const double dn = std::clamp(std::nearbyint(charge * dn_per_e), 0.0, 255.0);
      dst[x] = output_lut_[static_cast<int>(dn)];
    }
  });
  return out;
}

}  // namespace darkslam::sim
