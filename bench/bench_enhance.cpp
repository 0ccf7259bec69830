// Time per 640x480 gray frame of every enhancer (and the denoisers). Run:
//   build/bin/bench_enhance --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// and read the median rows. The frame is the first TUM fr1_rpy image at a quarter of its
// exposure (../shared/data), or a synthetic one without ../shared. Models come from
// $DARKSLAM_MODELS or ../shared/models.
#include <benchmark/benchmark.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdlib>
#include <filesystem>

#include "enhance/enhancer.h"
#include "enhance/nn.h"

namespace fs = std::filesystem;
using namespace darkslam::enhance;

namespace {

fs::path shared_dir() { return fs::path(DARKSLAM_SOURCE_DIR) / ".." / "shared"; }

const cv::Mat& dark_frame() {
  static const cv::Mat frame = [] {
    cv::Mat gray;
    const fs::path rgb = shared_dir() / "data" / "tum_fr1_rpy" / "rgb";
    std::error_code ec;
    if (fs::is_directory(rgb, ec)) {
      std::vector<fs::path> files;
      for (const auto& e : fs::directory_iterator(rgb)) files.push_back(e.path());
      std::sort(files.begin(), files.end());
      if (!files.empty()) gray = cv::imread(files.front().string(), cv::IMREAD_GRAYSCALE);
    }
    if (gray.empty() || gray.size() != cv::Size(640, 480)) {
      gray.create(480, 640, CV_8UC1);
      cv::randu(gray, 0, 255);
      cv::GaussianBlur(gray, gray, {0, 0}, 3);
    }
    gray.convertTo(gray, CV_8U, 0.25);
    return gray;
  }();
  return frame;
}

EnhancerOptions options() {
  EnhancerOptions o;
  if (const char* env = std::getenv("DARKSLAM_MODELS"); !(env && *env)) o.models_dir = shared_dir() / "models";
  return o;
}

void BM_Enhance(benchmark::State& state, const std::string& spec) {
  std::unique_ptr<Enhancer> e;
  try {
    e = make_enhancer(spec, options());
  } catch (const std::exception& ex) {
    state.SkipWithError(ex.what());
    return;
  }
  EnhanceOutput out;
  e->apply(dark_frame(), out);  // first call allocates; time the steady state
  for (auto _ : state) {
    e->apply(dark_frame(), out);
    benchmark::DoNotOptimize(out.gray.data);
  }
  state.SetLabel(nn::kernel_isa() + " kernels, " + std::to_string(cv::getNumThreads()) + " threads");
}

const int kRegistered = [] {
  const std::vector<std::string> specs{
      "none", "gamma:2", "gamma:4", "hist", "clahe",
      "sci:easy", "sci:medium", "sci:difficult", "zerodcepp:scale=12", "zerodcepp:scale=8", "zerodce",
      "none+denoise=bilateral", "none+denoise=guided", "none+denoise=nlm", "none+denoise=temporal",
      "sci:medium+denoise=bilateral", "sci:medium+denoise=temporal"};
  for (const auto& spec : specs) {
    auto* b = benchmark::RegisterBenchmark(spec.c_str(), BM_Enhance, spec)->Unit(benchmark::kMillisecond)->UseRealTime();
    if (spec == "zerodce" || spec.find("nlm") != std::string::npos) b->MinTime(2.0);
  }
  const fs::path onnx = shared_dir() / "models" / "test" / "egan_like_w4.onnx";
  const std::string onnx_spec = "onnx:" + onnx.string() + ",preset=enlightengan";
  benchmark::RegisterBenchmark("onnx:egan_like_w4.onnx,preset=enlightengan", BM_Enhance, onnx_spec)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime()
      ->Iterations(3);
  return 0;
}();

}  // namespace

BENCHMARK_MAIN();
