// Speed of the simulators: the room scene set-up, one rendered frame, the sensor model, and
// the simulator's per-frame work on a real image. Figures go into docs/benchmarks.md.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <opencv2/core.hpp>

#include "sim/camera_path.h"
#include "sim/render_dataset.h"
#include "sim/renderer.h"
#include "sim/scene.h"
#include "sim/sensor_model.h"
#include "sim/simulator.h"

using namespace darkslam;
using namespace darkslam::sim;

namespace {

std::vector<SE3> bench_poses(int n) {
  std::vector<double> t;
  for (int i = 0; i < n; ++i) t.push_back(i / 20.0);
  return rectangle_trajectory(RectanglePath{}, t, n / 20.0, 2, 1);
}

}  // namespace

static void BM_MakeRoomScene(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(make_room_scene());
}
BENCHMARK(BM_MakeRoomScene)->Unit(benchmark::kMillisecond);

// One 640x480 frame of the room: visibility, shading, edge anti-aliasing.
static void BM_RenderLuminance(benchmark::State& state) {
  Scene scene = make_room_scene();
  scene.set_work_plane_illuminance(7.0);
  const Renderer renderer(scene, render_camera(20.0));
  const auto poses = bench_poses(400);
  cv::Mat luminance;
  size_t i = 0;
  for (auto _ : state) {
    renderer.render(poses[i++ % poses.size()], luminance);
    benchmark::DoNotOptimize(luminance.data);
  }
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderLuminance)->Unit(benchmark::kMillisecond)->UseRealTime();

// The sensor model on a 640x480 frame of ~700 e- (the shaded level): Poisson, read noise, ADC.
static void BM_SensorExpose(benchmark::State& state) {
  const SensorModel sensor({}, 1, cv::Size(640, 480));
  cv::Mat signal(480, 640, CV_32FC1);
  cv::randu(signal, 0.0, 1400.0);
  uint64_t frame = 0;
  for (auto _ : state) benchmark::DoNotOptimize(sensor.expose(signal, frame++).data);
}
BENCHMARK(BM_SensorExpose)->Unit(benchmark::kMillisecond)->UseRealTime();

// The simulator's work per frame (linearize, scale, sensor) on a textured 640x480 image.
static void BM_SimulateFrame(benchmark::State& state) {
  const SensorModel sensor({}, 1, cv::Size(640, 480));
  cv::Mat gray(480, 640, CV_8UC1);
  cv::randu(gray, 0, 256);
  uint64_t frame = 0;
  for (auto _ : state) {
    cv::Mat signal = linearize(gray) * (0.12 * 10000.0);
    benchmark::DoNotOptimize(sensor.expose(signal, frame++).data);
  }
}
BENCHMARK(BM_SimulateFrame)->Unit(benchmark::kMillisecond)->UseRealTime();

// A whole frame of darkslam render (luminance, photometry, sensor model; not the PNG) on one
// thread: its CPU time is the work per frame whatever else the machine is doing, and an idle
// machine with n cores renders about n / (that time) frames a second.
static void BM_RenderFrameOneThread(benchmark::State& state) {
  tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
  Scene scene = make_room_scene();
  scene.set_work_plane_illuminance(1.0);
  const Renderer renderer(scene, render_camera(20.0));
  const SensorModel sensor({}, 1, cv::Size(640, 480));
  const double k = PhotometricCamera{}.electrons_per_nit(0.05);
  const auto poses = bench_poses(400);
  cv::Mat luminance;
  uint64_t i = 0;
  for (auto _ : state) {
    renderer.render(poses[i % poses.size()], luminance);
    benchmark::DoNotOptimize(sensor.expose(luminance * k, i++).data);
  }
  state.counters["frames/s/core"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderFrameOneThread)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
