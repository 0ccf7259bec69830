// Vocabulary speed: loading the shipped file, quantizing one image's descriptors into a bag of
// words and feature vector, and a keyframe-database query.
//
//   build/bin/bench_vocab --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
//
// The descriptors are those of frames 100, 110, ... of ../shared/data/tum_fr1_rpy (1000 ORB
// features each); without the shared data only the load benchmark runs. Figures:
// docs/benchmarks.md, section "Vocabulary".
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "feature/orb_extractor.h"
#include "place/keyframe_database.h"
#include "place/vocabulary.h"

namespace fs = std::filesystem;
using namespace darkslam;

namespace {

fs::path shared_dir() {
  if (const char* env = std::getenv("DARKSLAM_SHARED"); env && *env) return env;
  return fs::path(DARKSLAM_SOURCE_DIR) / ".." / "shared";
}

fs::path vocabulary_file() { return fs::path(DARKSLAM_SOURCE_DIR) / "data" / "vocab" / "darkslam_k10_L5.dsv"; }

const place::Vocabulary& vocabulary() {
  static const place::Vocabulary v = place::Vocabulary::load(vocabulary_file());
  return v;
}

// Descriptors of 40 frames (100, 110, ..., 490).
const std::vector<cv::Mat>& descriptors() {
  static const std::vector<cv::Mat> out = [] {
    std::vector<cv::Mat> d;
    const fs::path dir = shared_dir() / "data" / "tum_fr1_rpy" / "rgb";
    std::vector<fs::path> files;
    if (fs::is_directory(dir)) {
      for (const auto& e : fs::directory_iterator(dir)) files.push_back(e.path());
    }
    std::sort(files.begin(), files.end());
    feature::OrbExtractor extractor;
    for (size_t i = 100; i < files.size() && d.size() < 40; i += 10) {
      std::vector<cv::KeyPoint> keypoints;
      cv::Mat desc;
      extractor.extract(cv::imread(files[i].string(), cv::IMREAD_GRAYSCALE), keypoints, desc);
      d.push_back(desc);
    }
    return d;
  }();
  return out;
}

void BM_LoadShippedVocabulary(benchmark::State& state) {
  for (auto _ : state) {
    place::Vocabulary v = place::Vocabulary::load(vocabulary_file());
    benchmark::DoNotOptimize(v.n_words());
  }
  state.counters["MB"] = static_cast<double>(fs::file_size(vocabulary_file())) / 1e6;
}
BENCHMARK(BM_LoadShippedVocabulary)->Unit(benchmark::kMillisecond);

void BM_TransformImage(benchmark::State& state) {
  if (descriptors().empty()) {
    state.SkipWithError("../shared/data/tum_fr1_rpy not found");
    return;
  }
  const auto& v = vocabulary();
  size_t i = 0;
  for (auto _ : state) {
    place::BowVector bow;
    feature::FeatureGroups groups;
    v.transform(descriptors()[i++ % descriptors().size()], v.depth() - 2, bow, groups);
    benchmark::DoNotOptimize(bow.size());
  }
}
BENCHMARK(BM_TransformImage)->Unit(benchmark::kMicrosecond);

// A query against a database of 40 real keyframes repeated to `range(0)` entries.
void BM_DatabaseQuery(benchmark::State& state) {
  if (descriptors().empty()) {
    state.SkipWithError("../shared/data/tum_fr1_rpy not found");
    return;
  }
  const auto& v = vocabulary();
  std::vector<place::BowVector> bows;
  for (const auto& d : descriptors()) bows.push_back(v.transform(d));
  place::KeyframeDatabase db(v.n_words());
  for (int64_t k = 0; k < state.range(0); ++k) db.add(static_cast<uint64_t>(k), bows[static_cast<size_t>(k) % bows.size()]);
  size_t i = 0;
  for (auto _ : state) {
    auto r = db.query(bows[i++ % bows.size()], 10);
    benchmark::DoNotOptimize(r.data());
  }
}
BENCHMARK(BM_DatabaseQuery)->Arg(100)->Arg(1000)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
