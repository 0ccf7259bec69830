// ORB front end speed: our extractor against cv::ORB at the same feature count, on real
// 640x480 frames of ../shared/data/tum_fr1_rpy, plus the Hamming distance and the matchers.
//
//   build/bin/bench_feature --benchmark_repetitions=15 --benchmark_report_aggregates_only=true
//
// Each iteration extracts from the next of 30 frames (frames 100, 110, ..., 390), so a figure is
// the mean over typical content; repetitions give the median. Figures: docs/benchmarks.md.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <thread>
#include <vector>

#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/thread_priority.h"
#include "feature/matcher.h"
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

void BM_Orb_OpenCV(benchmark::State& state);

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
void BM_Orb_OursBuiltinDescriptor(benchmark::State& state) {
  feature::OrbExtractorOptions o;
  o.descriptor = feature::DescriptorBackend::Builtin;
  run_ours(state, o);
}
// The parallel extraction while another thread computes without pause, as local mapping does
// through a bundle adjustment, at nice value state.range(0) added to the caller's
// (DarkSLAM.threads.backgroundNice): what the pool's second thread gets of the other core.
void BM_Orb_OursBesideABusyThread(benchmark::State& state) {
  if (!have_frames(state)) return;
  std::atomic<bool> stop{false};
  std::atomic<double> sink{0};
  std::thread busy([&, nice = static_cast<int>(state.range(0))] {
    lower_this_thread_priority(nice);
    double x = 1.0;
    while (!stop.load(std::memory_order_relaxed)) {
      for (int i = 0; i < 10000; ++i) x = x * 1.0000001 + 1e-9;
      sink.store(x, std::memory_order_relaxed);
    }
  });
  run_ours(state, {});
  stop = true;
  busy.join();
}
void BM_Orb_OursSerialBuiltinDescriptor(benchmark::State& state) {
  feature::OrbExtractorOptions o;
  o.descriptor = feature::DescriptorBackend::Builtin;
  o.parallel = false;
  run_ours(state, o);
}
// cv::ORB in one thread, for comparison with the serial variants.
void BM_Orb_OpenCVSerial(benchmark::State& state) {
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  BM_Orb_OpenCV(state);
  cv::setNumThreads(threads);
}
// `darkslam run`'s default spread (ORBextractor.quadtreeOversample 3).
void BM_Orb_OursOversample3(benchmark::State& state) {
  feature::OrbExtractorOptions o;
  o.quadtree_oversample = 3.0;
  run_ours(state, o);
}
// The configuration whose inliers reach cv::ORB's (docs/benchmarks.md, quality): strongest
// corners first, level shares by 1/scale.
void BM_Orb_OursStrongest(benchmark::State& state) {
  feature::OrbExtractorOptions o;
  o.quadtree_oversample = 20.0;
  o.per_level_by_area = false;
  run_ours(state, o);
}
void BM_Orb_OursStrongestSerial(benchmark::State& state) {
  feature::OrbExtractorOptions o;
  o.quadtree_oversample = 20.0;
  o.per_level_by_area = false;
  o.parallel = false;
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

// Frames 100 and 101, for the matcher benchmarks.
const std::vector<cv::Mat>& consecutive_frames() {
  static const std::vector<cv::Mat> images = [] {
    std::vector<cv::Mat> out;
    const fs::path dir = shared_dir() / "data" / "tum_fr1_rpy" / "rgb";
    std::vector<fs::path> files;
    if (fs::is_directory(dir)) {
      for (const auto& e : fs::directory_iterator(dir)) files.push_back(e.path());
    }
    std::sort(files.begin(), files.end());
    for (size_t i = 100; i < files.size() && out.size() < 2; ++i) out.push_back(cv::imread(files[i].string(), cv::IMREAD_GRAYSCALE));
    return out;
  }();
  return images;
}

// Features of two consecutive frames, for the matcher benchmarks.
struct FramePair {
  feature::FrameFeatures f1, f2;
};
const FramePair& frame_pair() {
  static const FramePair pair = [] {
    feature::OrbExtractor extractor;
    FramePair p;
    for (int k = 0; k < 2; ++k) {
      std::vector<cv::KeyPoint> kps;
      cv::Mat d;
      extractor.extract(consecutive_frames()[static_cast<size_t>(k)], kps, d);
      auto f = feature::FrameFeatures::build_undistorted(kps, d, extractor.levels(), {0, 640, 0, 480});
      (k == 0 ? p.f1 : p.f2) = std::move(f);
    }
    return p;
  }();
  return pair;
}

void BM_Match_BruteForce1000(benchmark::State& state) {
  if (!have_frames(state)) return;
  const FramePair& p = frame_pair();
  size_t n = 0;
  for (auto _ : state) n += feature::match_brute_force(p.f1.descriptors, p.f2.descriptors, 1.0, true).size();
  state.counters["matches"] = static_cast<double>(n) / static_cast<double>(state.iterations());
}

// Every keypoint of frame 1 predicted at its own position in frame 2 (radius 15 px at level 0,
// levels -1..+1 as ORB-SLAM2's motion-model search).
void BM_Match_Projection1000(benchmark::State& state) {
  if (!have_frames(state)) return;
  const FramePair& p = frame_pair();
  std::vector<feature::ProjectionQuery> queries;
  for (int i = 0; i < static_cast<int>(p.f1.size()); ++i) {
    queries.push_back({p.f1.undistorted_px[static_cast<size_t>(i)], p.f1.level(i), p.f1.descriptor(i), 1.0, p.f1.angle(i)});
  }
  feature::ProjectionSearchOptions o;
  o.radius = 15;
  o.levels_above = 1;
  o.nn_ratio = 1.0;
  o.check_orientation = true;
  size_t n = 0;
  for (auto _ : state) {
    const auto r = feature::search_by_projection(queries, p.f2, o);
    n += static_cast<size_t>(std::count_if(r.begin(), r.end(), [](int i) { return i >= 0; }));
  }
  state.counters["matches"] = static_cast<double>(n) / static_cast<double>(state.iterations());
}

// Epipolar search over all 1000 x 1000 pairs with a generic fundamental matrix.
void BM_Match_Epipolar1000(benchmark::State& state) {
  if (!have_frames(state)) return;
  const FramePair& p = frame_pair();
  Mat33 K;
  K << 517.3, 0, 318.6, 0, 516.5, 255.3, 0, 0, 1;
  const SE3 T_c2_w(Eigen::AngleAxisd(0.02, Vec3::UnitY()).toRotationMatrix(), Vec3(-0.05, 0, 0));
  const auto g = feature::epipolar_geometry(SE3::identity(), T_c2_w, K);
  size_t n = 0;
  for (auto _ : state) n += feature::search_epipolar(p.f1, p.f2, g).size();
  state.counters["matches"] = static_cast<double>(n) / static_cast<double>(state.iterations());
}

}  // namespace

BENCHMARK(BM_Match_BruteForce1000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Match_Projection1000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Match_Epipolar1000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Orb_Ours)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Orb_OpenCV)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Orb_OursSerial)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Orb_OursBesideABusyThread)->Arg(0)->Arg(5)->Arg(10)->Arg(19)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Orb_OursBuiltinDescriptor)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Orb_OursSerialBuiltinDescriptor)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Orb_OpenCVSerial)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Orb_OursAdaptive)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Orb_OursOversample3)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Orb_OursStrongest)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Orb_OursStrongestSerial)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
