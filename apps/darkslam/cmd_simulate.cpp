// darkslam simulate: a well-lit sequence to a physically plausible low-light one (sim/simulator.h).
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <memory>

#include "command.h"
#include "common/error.h"
#include "io/dataset.h"
#include "sim/simulator.h"

namespace {

struct Args {
  std::string dataset;
  std::string out;
  std::string preset;
  double exposure = 0.0;
  int64_t seed = 1;
  darkslam::sim::SensorParams sensor;
  bool motion_blur = false;
  std::string blur_source = "auto";
  int blur_samples = 0;
  bool quiet = false;
};

darkslam::app::RunFn setup(CLI::App& sub) {
  auto args = std::make_shared<Args>();
  auto& s = args->sensor;
  sub.add_option("--dataset", args->dataset, "Input sequence (any dataset spec, see README)")->required();
  sub.add_option("--out", args->out, "Output folder; written in the layout of the input")->required();
  auto* preset = sub.add_option("--preset", args->preset,
                                "Benchmark level: shaded (exposure 0.45), semidark (0.25), dark (0.12), extreme (0.05);"
                                " full well 10000 e-, read noise 3 e-, gain 0 dB, linear output")
                     ->check(CLI::IsMember({"shaded", "semidark", "dark", "extreme"}));
  auto* exposure = sub.add_option("--exposure", args->exposure,
                                  "Exposure factor [-]: light collected relative to the input frames (1 = same)")
                       ->check(CLI::Range(1e-6, 100.0));
  preset->excludes(exposure);
  sub.add_option("--seed", args->seed, "Random seed (the result is a function of it) [default 1]")
      ->check(CLI::NonNegativeNumber);
  sub.add_option("--full-well", s.full_well_e,
                                   "Full-well capacity [e-]: charge read as DN 255 at 0 dB gain [default 10000]")
                        ->check(CLI::Range(1.0, 1e7));
  sub.add_option("--read-noise", s.read_noise_e, "Read noise [e- rms] per pixel and frame [default 3]")
          ->check(CLI::Range(0.0, 1e4));
  sub.add_option("--gain", s.gain_db, "Analog gain [dB], applied before quantization [default 0]")
                   ->check(CLI::Range(0.0, 48.0));
  sub.add_option("--dark-current", s.dark_current_e_per_s, "Dark current [e-/s] per pixel [default 0]")
      ->check(CLI::Range(0.0, 1e7));
  sub.add_option("--exposure-time", s.exposure_time_s,
                 "Exposure (integration) time [s] for dark current and motion blur [default: the first frame"
                 " interval of the input]")
      ->check(CLI::Range(1e-6, 10.0));
  sub.add_option("--dsnu", s.dsnu_e, "Dark signal non-uniformity [e- rms], fixed per-pixel offset [default 0]")
      ->check(CLI::Range(0.0, 1e4));
  sub.add_option("--prnu", s.prnu, "Photo-response non-uniformity [fraction rms], fixed per-pixel gain [default 0]")
      ->check(CLI::Range(0.0, 0.5));
  sub.add_option("--row-noise", s.row_noise_e, "Row noise [e- rms]: offset shared by a row, new each frame [default 0]")
      ->check(CLI::Range(0.0, 1e4));
  sub.add_option("--gamma", s.gamma,
                               "Output encoding exponent [-]: out = 255 (DN/255)^(1/gamma); 1 = linear [default 1]")
                    ->check(CLI::Range(0.1, 10.0));
  sub.add_flag("--motion-blur", args->motion_blur,
               "Integrate the scene over the exposure time (camera motion during the exposure)");
  sub.add_option("--blur-source", args->blur_source,
                 "Motion for the blur: poses (ground-truth rotations + intrinsics), flow (optical flow to the"
                 " neighbouring frames) or auto (poses when available) [default auto]")
      ->check(CLI::IsMember({"auto", "poses", "flow"}));
  sub.add_option("--blur-samples", args->blur_samples,
                 "Sub-exposure images averaged for the blur [count]; 0 = enough for <= 0.5 px steps [default 0]")
      ->check(CLI::Range(0, 256));
  sub.add_flag("--quiet", args->quiet, "No progress line");

  return [args, preset, exposure]() {
    using namespace darkslam;
    if (preset->count() == 0 && exposure->count() == 0) {
      fmt::print(stderr, "simulate: give --preset NAME or --exposure E\n");
      return 2;
    }
    sim::SimulateOptions options;
    // A preset gives the exposure factor and the reference sensor; explicit options override it.
    options.exposure = preset->count() ? sim::sensor_preset(args->preset).exposure : args->exposure;
    options.sensor = args->sensor;
    options.seed = static_cast<uint64_t>(args->seed);
    options.motion_blur = args->motion_blur;
    options.blur_source = sim::parse_blur_source(args->blur_source);
    options.blur_samples = args->blur_samples;
    options.progress = !args->quiet;
    io::DatasetOptions dataset_options;
    dataset_options.color = io::ColorMode::Gray;
    auto dataset = io::open_dataset(args->dataset, dataset_options);
    const auto report = sim::simulate_dataset(*dataset, args->out, options);
    spdlog::info("simulate: wrote {} frames to {} (mean {:.2f} DN, exposure time {} s, motion blur {}{})",
                 report.frames, args->out, report.mean_dn, report.exposure_time_s, report.blur,
                 report.blur_samples_max ? fmt::format(", up to {} samples", report.blur_samples_max) : "");
    return 0;
  };
}

darkslam::app::Registration reg{"simulate", "Turn a well-lit sequence into a low-light one (physical sensor model)",
                                setup};

}  // namespace
