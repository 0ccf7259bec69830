// darkslam render: a synthetic sequence with exact ground truth, written as a TUM layout
// (rgb/NNNNNN.png, rgb.txt, groundtruth.txt with T_w_c, camera.yaml with ORB-SLAM2 keys).
//
// Photometry: the renderer gives each pixel the luminance L [cd/m^2] it sees; the lens puts
// E = pi L cos^4(a) / (4 N^2) lux on the sensor (a: off-axis angle, N: f-number); a pixel of
// pitch p collects QE * E * q * p^2 * T electrons in the exposure time T, with q photons per
// lux-second-square-metre of the light's spectrum. The sensor model (sensor_model.h) turns
// them into 8-bit values. The lamps are set so that the room's work plane gets --lux.
// With blur_samples > 1 each frame integrates the scene over its exposure interval (centred on
// the timestamp, whose pose is the ground truth) as the mean of that many rendered views.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "io/settings.h"
#include "sim/sensor_model.h"

namespace darkslam::sim {

struct PhotometricCamera {
  double f_number = 1.4;              // [-] lens aperture
  double exposure_time_s = 0.0;       // [s]; 0: the frame period 1/fps
  double pixel_pitch_um = 3.45;       // [um] (Sony IMX250, the sensor of the paper's DFK 33UX250)
  double quantum_efficiency = 0.5;    // [-] mean over the lamps' spectrum
  double photons_per_lux_s_m2 = 9.5e15;  // [1/(lx s m^2)] white LED: ~300 lm/W, mean photon 2.2 eV

  // Electrons per (cd/m^2) on the optical axis during one exposure.
  double electrons_per_nit(double exposure_time_s) const;
};

// Illuminance levels [lx]: bright 20 (well exposed with the default camera), and the paper's
// Shaded (5-9 lx), Semi-dark (3-5 lx) and Dark (0-2 lx) sequences at the middle of their range.
struct LuxPreset {
  std::string name;
  double lux;
};
const std::vector<LuxPreset>& lux_presets();
double lux_preset(const std::string& name);  // Error for an unknown name

struct RenderOptions {
  std::string scene = "room";
  std::string trajectory = "rectangle";
  std::string gaze = "centre";  // rectangle: centre, forward or outward (sim::Gaze)
  int laps = 2;
  double fps = 20.0;       // [Hz]
  int frames = 400;
  double lux = 20.0;       // [lx] mean illuminance on the work plane (0.75 m)
  uint64_t seed = 1;       // sensor noise and hand-held shake; the room itself is fixed
  PhotometricCamera camera;
  SensorParams sensor;     // full well, read noise, gain, gamma, noise on/off
  int blur_samples = 0;    // > 1: motion blur, the mean of that many views over the exposure
  bool progress = true;

  void validate() const;   // Error naming the option
  std::string describe() const;
};

// Intrinsics of the rendered camera: 640x480, f = 525 px, principal point at the image centre
// (319.5, 239.5), no distortion.
io::CameraParams render_camera(double fps);

struct RenderReport {
  size_t frames = 0;
  double mean_dn = 0.0;
  double lamp_intensity_cd = 0.0;  // each of the lamps
  double exposure_time_s = 0.0;
  double seconds = 0.0;            // wall time of the whole run
};

RenderReport render_dataset(const std::filesystem::path& out_dir, const RenderOptions& options);

}  // namespace darkslam::sim
