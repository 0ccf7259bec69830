// darkslam render: a synthetic indoor sequence with exact ground truth (sim/render_dataset.h).
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <memory>

#include "command.h"
#include "sim/render_dataset.h"

namespace {

struct Args {
  darkslam::sim::RenderOptions options;
  std::string out;
  std::string preset;
  int64_t seed = 1;
  bool noise_free = false;
  bool quiet = false;
};

darkslam::app::RunFn setup(CLI::App& sub) {
  auto args = std::make_shared<Args>();
  auto& o = args->options;
  sub.add_option("--out", args->out, "Output folder (TUM layout: rgb/, rgb.txt, groundtruth.txt, camera.yaml)")->required();
  sub.add_option("--scene", o.scene, "Scene: room (6 x 5 x 2.8 m, textured, furnished) [default room]")
      ->check(CLI::IsMember({"room"}));
  sub.add_option("--trajectory", o.trajectory,
                 "Camera path: rectangle (hand-held loop around the room's centre, 3.2 x 2.4 m) [default rectangle]")
      ->check(CLI::IsMember({"rectangle"}));
  sub.add_option("--gaze", o.gaze,
                 "Where the camera looks: centre (the table in the middle of the room), forward (along the path, as a "
                 "robot's camera) or outward (sideways at the walls) [default centre]")
      ->check(CLI::IsMember({"centre", "forward", "outward"}));
  sub.add_option("--laps", o.laps, "Laps of the path over the sequence [count, default 2]")->check(CLI::Range(1, 100));
  sub.add_option("--fps", o.fps, "Frame rate [Hz, default 20]")->check(CLI::Range(0.1, 1000.0));
  sub.add_option("--frames", o.frames, "Number of frames [count, default 400]")->check(CLI::Range(1, 1000000));
  auto* lux = sub.add_option("--lux", o.lux,
                             "Mean illuminance on the work plane 0.75 m above the floor [lx, default 20]; the four"
                             " ceiling lamps are scaled to give it")
                  ->check(CLI::Range(0.0, 1e5));
  auto* preset = sub.add_option("--preset", args->preset,
                                "Light level: bright (20 lx), shaded (7 lx), semidark (4 lx), dark (1 lx): the paper's"
                                " Shaded 5-9, Semi-dark 3-5 and Dark 0-2 lx at the middle of their ranges")
                     ->check(CLI::IsMember({"bright", "shaded", "semidark", "dark"}));
  preset->excludes(lux);
  sub.add_option("--seed", args->seed, "Random seed for sensor noise and hand-held shake [default 1]")
      ->check(CLI::NonNegativeNumber);
  sub.add_option("--f-number", o.camera.f_number, "Lens f-number [-, default 1.4]")->check(CLI::Range(0.5, 64.0));
  sub.add_option("--exposure-time", o.camera.exposure_time_s, "Exposure time [s, default 1/fps]")
      ->check(CLI::Range(1e-6, 10.0));
  sub.add_option("--pixel-pitch", o.camera.pixel_pitch_um, "Pixel pitch [um, default 3.45]")->check(CLI::Range(0.1, 100.0));
  sub.add_option("--qe", o.camera.quantum_efficiency, "Quantum efficiency [-, default 0.5]")->check(CLI::Range(0.01, 1.0));
  sub.add_option("--full-well", o.sensor.full_well_e, "Full-well capacity [e-], read as DN 255 at 0 dB [default 10000]")
      ->check(CLI::Range(1.0, 1e7));
  sub.add_option("--read-noise", o.sensor.read_noise_e, "Read noise [e- rms, default 3]")->check(CLI::Range(0.0, 1e4));
  sub.add_option("--gain", o.sensor.gain_db, "Analog gain before quantization [dB, default 0]")->check(CLI::Range(0.0, 48.0));
  sub.add_option("--gamma", o.sensor.gamma, "Output encoding exponent [-]: 255 (DN/255)^(1/gamma); 1 = linear [default 1]")
      ->check(CLI::Range(0.1, 10.0));
  sub.add_option("--blur-samples", o.blur_samples,
                 "Motion blur: mean of this many views over the exposure time [count; 0 or 1 = off, default 0]")
      ->check(CLI::Range(0, 64));
  sub.add_flag("--noise-free", args->noise_free, "No shot or read noise: the expected value of every pixel, quantized");
  sub.add_flag("--quiet", args->quiet, "No progress line");

  return [args, preset]() {
    using namespace darkslam;
    sim::RenderOptions options = args->options;
    if (preset->count()) options.lux = sim::lux_preset(args->preset);
    options.seed = static_cast<uint64_t>(args->seed);
    options.sensor.noise = !args->noise_free;
    options.progress = !args->quiet;
    const auto report = sim::render_dataset(args->out, options);
    spdlog::info("render: wrote {} frames to {} in {:.1f} s ({:.1f} frames/s); mean {:.1f} DN; lamps {:.3g} cd each, "
                 "exposure {} s",
                 report.frames, args->out, report.seconds, report.frames / report.seconds, report.mean_dn,
                 report.lamp_intensity_cd, report.exposure_time_s);
    return 0;
  };
}

darkslam::app::Registration reg{"render", "Render a synthetic indoor sequence with exact ground truth", setup};

}  // namespace
