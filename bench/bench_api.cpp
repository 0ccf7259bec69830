// The library's per-frame overhead over the CLI's: the same frame through darkslam::System::track
// (libdarkslam.so, the public API) and through the calls pipeline::run makes per frame (Frontend::prepare,
// then pipeline::Stepper: pacing, extraction, tracking, the recorder) without reading a dataset. A black frame
// keeps the stages' own work small (no keypoints: tracking stays NOT_INITIALIZED). The stages'
// time varies by more than the overhead from run to run, so each frame's time outside the three
// timed stages (enhance, extract, track) is the figure, `outside_stages_us`: the same
// bookkeeping on both sides (the light measured for a method that does not report it, the
// recorder) plus, for the library, its own cost (input checks, the frame's wrapping, the
// result's conversion). See docs/benchmarks.md, "Library overhead".
#include <benchmark/benchmark.h>

#include <darkslam/darkslam.h>

#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>

#include "common/timer.h"
#include "pipeline/frontend.h"
#include "pipeline/stepper.h"

namespace fs = std::filesystem;
using namespace darkslam;

namespace {

// A settings file with TUM fr1's intrinsics (the size is taken from the frames).
std::string settings_file() {
  const fs::path file = fs::temp_directory_path() / "darkslam_bench_api.yaml";
  std::ofstream(file) << "%YAML:1.0\nCamera.fx: 517.3\nCamera.fy: 516.5\nCamera.cx: 318.6\nCamera.cy: 255.3\n"
                         "Camera.fps: 30\n";
  return file.string();
}

cv::Mat frame(int64_t channels) {
  return cv::Mat::zeros(480, 640, channels == 3 ? CV_8UC3 : CV_8UC1);
}

constexpr int64_t kPeriodNs = 33'333'333;

void BM_CliPerFrame(benchmark::State& state) {
  const std::string file = settings_file();
  pipeline::FrontendOptions o;
  o.enhancer = "none";
  o.vocabulary = "none";
  o.mapping_thread = false;
  pipeline::Frontend frontend(io::Settings::load(file), *io::Settings::load(file).camera(), o);
  pipeline::Stepper stepper(frontend, false);
  pipeline::RunClock clock;
  const cv::Mat image = frame(state.range(0));
  int64_t t_ns = 0;
  size_t index = 0;
  double outside_ms = 0;
  for (auto _ : state) {
    Stopwatch wall;
    pipeline::SourceFrame source;
    source.frame.image = image;
    source.frame.t_ns = t_ns += kPeriodNs;
    source.frame.index = index++;
    source.arrival_s = clock.elapsed_s();
    pipeline::PreparedFrame p = frontend.prepare(std::move(source), stepper.extract_ahead());
    const pipeline::FrameStep step = stepper.track(p, clock);
    benchmark::DoNotOptimize(step);
    outside_ms += wall.elapsed_ms() - (step.times.enhance + step.times.extract + step.times.track);
  }
  state.counters["outside_stages_us"] = benchmark::Counter(1000.0 * outside_ms, benchmark::Counter::kAvgIterations);
  state.SetLabel(state.range(0) == 3 ? "640x480 BGR" : "640x480 gray");
}

void BM_LibraryTrack(benchmark::State& state) {
  darkslam::Options o;
  o.enhancer = "none";
  o.vocabulary = "none";
  o.mapping_thread = false;
  darkslam::System slam(settings_file(), o);
  const cv::Mat image = frame(state.range(0));
  int64_t t_ns = 0;
  double outside_ms = 0;
  for (auto _ : state) {
    Stopwatch wall;
    const darkslam::TrackResult r = slam.track(image, t_ns += kPeriodNs);
    benchmark::DoNotOptimize(r);
    outside_ms += wall.elapsed_ms() - (r.enhance_ms + r.extract_ms + r.track_ms);
  }
  state.counters["outside_stages_us"] = benchmark::Counter(1000.0 * outside_ms, benchmark::Counter::kAvgIterations);
  state.SetLabel(state.range(0) == 3 ? "640x480 BGR" : "640x480 gray");
}

}  // namespace

// Interleaved, so that a slower spell of the machine does not fall on one side only.
BENCHMARK(BM_CliPerFrame)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LibraryTrack)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CliPerFrame)->Arg(3)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LibraryTrack)->Arg(3)->Unit(benchmark::kMicrosecond);

int main(int argc, char** argv) {
  spdlog::set_level(spdlog::level::warn);  // the systems' start-up lines, once per repetition
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
