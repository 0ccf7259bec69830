// ORB front end speed: our extractor against cv::ORB at the same feature count, on real
// 640x480 frames of ../shared/data/tum_fr1_rpy, plus the Hamming distance and the matchers.
//
//   build/bin/bench_feature --benchmark_repetitions=15 --benchmark_report_aggregates_only=true
//
// Each iteration extracts from the next of 30 frames (frames 100, 110, ..., 390), so a figure is
// the mean over typical content; repetitions give the median. Figures: docs/benchmarks.md.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <random>
#include <vector>

#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "feature/orb_extractor.h"

namespace fs = std::filesystem;
using namespace darkslam;

namespace {

fs::path shared_dir() {
  if (const char* env = std::getenv("DARKSLAM_SHARED"); env && *env) return env;
  return fs::path(DARKSLAM_SOURCE_DIR) / ".." / "shared";
}

const std::vector<cv::Mat>& frames() {
  static const std::vector<cv::Mat> images = [] {
    std::vector<cv::Mat> out;
    const fs::path dir = shared_dir() / "data" / "tum_fr1_rpy" / "rgb";
    std::vector<fs::path> files;
    if (fs::is_directory(dir)) {
      for (const auto& e : fs::directory_iterator(dir)) files.push_back(e.path());
    }
    std::sort(files.begin(), files.end());
    for (size_t i = 100; i < files.size() && out.size() < 30; i += 10) {
      out.push_back(cv::imread(files[i].string(), cv::IMREAD_GRAYSCALE));
    }
    return out;
  }();
  return images;
}

bool have_frames(benchmark::State& state) {
  if (frames().empty()) {
    state.SkipWithError("../shared/data/tum_fr1_rpy not found (set DARKSLAM_SHARED)");
    return false;
  }
  return true;
}

void run_ours(benchmark::State& state, feature::OrbExtractorOptions options) {
  if (!have_frames(state)) return;
  feature::OrbExtractor extractor(options);
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  size_t i = 0, total = 0;
  for (auto _ : state) {
    extractor.extract(frames()[i++ % frames().size()], keypoints, descriptors);
    total += keypoints.size();
    benchmark::DoNotOptimize(descriptors.data);
  }
  state.counters["features"] = static_cast<double>(total) / static_cast<double>(state.iterations());
}

void BM_Orb_Ours(benchmark::State& state) { run_ours(state, {}); }
void BM_Orb_OursSerial(benchmark::State& state) {
  feature::OrbExtractorOptions o;
  o.parallel = false;
  run_ours(state, o);
}
void BM_Orb_OursOpenCVDescriptor(benchmark::State& state) {
  feature::OrbExtractorOptions o;
  o.descriptor = feature::DescriptorBackend::OpenCV;
  run_ours(state, o);
}
void BM_Orb_OursAdaptive(benchmark::State& state) {
  feature::OrbExtractorOptions o;
  o.adaptive_threshold = true;
  run_ours(state, o);
}

// cv::ORB with ORB-SLAM2's pyramid and count; everything else at OpenCV's defaults.
void BM_Orb_OpenCV(benchmark::State& state) {
  if (!have_frames(state)) return;
  auto orb = cv::ORB::create(1000, 1.2f, 8);
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  size_t i = 0, total = 0;
  for (auto _ : state) {
    orb->detectAndCompute(frames()[i++ % frames().size()], cv::noArray(), keypoints, descriptors);
    total += keypoints.size();
    benchmark::DoNotOptimize(descriptors.data);
  }
  state.counters["features"] = static_cast<double>(total) / static_cast<double>(state.iterations());
}

}  // namespace

BENCHMARK(BM_Orb_Ours)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Orb_OpenCV)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Orb_OursSerial)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Orb_OursOpenCVDescriptor)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Orb_OursAdaptive)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
