// Map file speed: serializing a map, writing it, and loading it back (parse only, and with the
// keyframes' bags of words recomputed with the shipped vocabulary, as `darkslam run --load-map`
// does).
//
//   build/bin/bench_map_io --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//
// The map is synthetic and sized like the one lap one of the rendered room leaves (issue 7's
// measurement, docs/benchmarks.md "Maps: save and load"): 30 keyframes of 1000 ORB-like
// features (random descriptors), 2500 points seen by 4 keyframes each.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <random>
#include <set>

#include "map/map_io.h"
#include "slam/place_recognition.h"

namespace fs = std::filesystem;
using namespace darkslam;

namespace {

const geometry::PinholeCamera& camera() {
  static const geometry::PinholeCamera c = [] {
    io::CameraParams p;
    p.fx = p.fy = 525, p.cx = 319.5, p.cy = 239.5, p.width = 640, p.height = 480;
    return geometry::PinholeCamera(p);
  }();
  return c;
}

const place::Vocabulary& vocabulary() {
  static const place::Vocabulary v =
      place::Vocabulary::load(fs::path(DARKSLAM_SOURCE_DIR) / "data" / "vocab" / "darkslam_k10_L5.dsv");
  return v;
}

std::shared_ptr<map::Map> make_map() {
  std::mt19937 rng(1);
  auto m = std::make_shared<map::Map>(0);
  std::vector<map::KeyFramePtr> kfs;
  const feature::ScaleLevels levels(8, 1.2);
  for (int k = 0; k < 30; ++k) {
    std::vector<cv::KeyPoint> kps;
    cv::Mat desc(1000, 32, CV_8U);
    for (int i = 0; i < 1000; ++i) {
      kps.emplace_back(cv::Point2f(static_cast<float>(rng() % 640), static_cast<float>(rng() % 480)), 31.f,
                       static_cast<float>(rng() % 360), 1.f, static_cast<int>(rng() % 8));
      for (int b = 0; b < 32; ++b) desc.at<uint8_t>(i, b) = static_cast<uint8_t>(rng());
    }
    auto f = std::make_shared<const feature::FrameFeatures>(
        feature::FrameFeatures::build(std::move(kps), desc, levels, camera()));
    kfs.push_back(std::make_shared<map::KeyFrame>(m->next_keyframe_id(), static_cast<size_t>(k * 7), k * 350'000'000LL,
                                                  f, SE3(Quat::Identity(), Vec3(0.05 * k, 0, 0))));
    m->add_keyframe(kfs.back());
  }
  std::vector<std::set<size_t>> used(kfs.size());
  for (int j = 0; j < 2500; ++j) {
    auto p = std::make_shared<map::MapPoint>(m->next_point_id(), Vec3(0.001 * j, 0.1, 3.0), 0);
    const size_t first = rng() % (kfs.size() - 4);
    for (size_t k = first; k < first + 4; ++k) {
      size_t idx;
      do idx = rng() % 1000;
      while (!used[k].insert(idx).second);
      p->add_observation(kfs[k].get(), idx);
      kfs[k]->set_point(idx, p);
    }
    p->update_descriptor();
    p->update_normal_and_depth();
    m->add_point(p);
  }
  for (auto& kf : kfs) kf->update_connections(15);  // ORB-SLAM's theta_min
  return m;
}

const std::shared_ptr<map::Map>& the_map() {
  static const auto m = make_map();
  return m;
}

const std::vector<uint8_t>& the_bytes() {
  static const std::vector<uint8_t> b = [] {
    const map::MapLock lock(*the_map());
    return map::serialize_map(lock, *the_map(), camera(), &vocabulary());
  }();
  return b;
}

void BM_Serialize(benchmark::State& state) {
  const auto& m = the_map();
  state.counters["MB"] = static_cast<double>(the_bytes().size()) / 1e6;
  const map::MapLock lock(*m);
  for (auto _ : state) benchmark::DoNotOptimize(map::serialize_map(lock, *m, camera(), &vocabulary()));
}
BENCHMARK(BM_Serialize)->Unit(benchmark::kMillisecond);

void BM_SaveToFile(benchmark::State& state) {
  const fs::path file = fs::temp_directory_path() / "bench_map_io.dsm";
  for (auto _ : state) benchmark::DoNotOptimize(map::save_map(file, *the_map(), camera(), &vocabulary()));
  fs::remove(file);
}
BENCHMARK(BM_SaveToFile)->Unit(benchmark::kMillisecond);

void BM_ParseWithoutBow(benchmark::State& state) {
  map::MapLoadOptions o;
  o.vocabulary = &vocabulary();
  for (auto _ : state) benchmark::DoNotOptimize(map::deserialize_map(the_bytes(), "bench", camera(), o));
}
BENCHMARK(BM_ParseWithoutBow)->Unit(benchmark::kMillisecond);

void BM_LoadFileWithBow(benchmark::State& state) {
  const fs::path file = fs::temp_directory_path() / "bench_map_io_load.dsm";
  map::save_map(file, *the_map(), camera(), &vocabulary());
  map::MapLoadOptions o;
  o.vocabulary = &vocabulary();
  o.compute_bow = [](map::KeyFrame& kf) {
    slam::BowData b = slam::compute_bow(vocabulary(), kf.features().descriptors);
    kf.set_bow(std::move(b.bow), std::move(b.groups));
  };
  for (auto _ : state) benchmark::DoNotOptimize(map::load_map(file, camera(), o));
  fs::remove(file);
}
BENCHMARK(BM_LoadFileWithBow)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
