// Time per 640x480 gray frame of every enhancer (and the denoisers). Run:
//   build/bin/bench_enhance --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// and read the median rows. The frame is the first TUM fr1_rpy image at a quarter of its
// exposure (../shared/data), or a synthetic one without ../shared. Models come from
// $DARKSLAM_MODELS or ../shared/models.
#include <benchmark/benchmark.h>

#include <opencv2/dnn.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdlib>
#include <filesystem>

#include "enhance/enhancer.h"
#include "enhance/nn.h"
#include "enhance/weights.h"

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

// The same frame at the benchmark's extreme level: a fifth of dark_frame()'s brightness (mean
// about 6 DN) with Gaussian noise of 0.5 DN, the reference sensor's noise there: `auto` takes its
// slowest path on it (full gain, curve and denoising).
const cv::Mat& extreme_frame() {
  static const cv::Mat frame = [] {
    cv::Mat f, noise(dark_frame().size(), CV_32F);
    dark_frame().convertTo(f, CV_32F, 0.2);
    cv::RNG rng(1);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 0.5);
    cv::Mat out;
    cv::Mat(f + noise).convertTo(out, CV_8U);
    return out;
  }();
  return frame;
}

EnhancerOptions options() {
  EnhancerOptions o;
  if (const char* env = std::getenv("DARKSLAM_MODELS"); !(env && *env)) o.models_dir = shared_dir() / "models";
  return o;
}

void BM_EnhanceFrame(benchmark::State& state, const std::string& spec, const cv::Mat& frame) {
  std::unique_ptr<Enhancer> e;
  try {
    e = make_enhancer(spec, options());
  } catch (const std::exception& ex) {
    state.SkipWithError(ex.what());
    return;
  }
  EnhanceOutput out;
  e->apply(frame, out);  // first call allocates; time the steady state
  for (auto _ : state) {
    e->apply(frame, out);
    benchmark::DoNotOptimize(out.gray.data);
  }
  state.SetLabel(nn::kernel_isa() + " kernels, " + std::to_string(cv::getNumThreads()) + " threads");
}

void BM_Enhance(benchmark::State& state, const std::string& spec) { BM_EnhanceFrame(state, spec, dark_frame()); }
void BM_EnhanceExtreme(benchmark::State& state, const std::string& spec) { BM_EnhanceFrame(state, spec, extreme_frame()); }

// The alternative measured against the hand-written kernels: the same networks built layer by
// layer in OpenCV DNN (network only, without the curves / Retinex step and 8-bit output).
int add_conv(cv::dnn::Net& net, const WeightFile& w, const std::string& name, int input, int cin, int cout) {
  cv::dnn::LayerParams lp;
  lp.set("kernel_size", 3);
  lp.set("pad", 1);
  lp.set("num_output", cout);
  lp.set("bias_term", true);
  const int shape[4] = {cout, cin, 3, 3};
  const auto weight = w.tensor(name + ".weight", {cout, cin, 3, 3});
  const auto bias = w.tensor(name + ".bias", {cout});
  lp.blobs = {cv::Mat(4, shape, CV_32F, const_cast<float*>(weight.data())).clone(),
              cv::Mat(1, cout, CV_32F, const_cast<float*>(bias.data())).clone()};
  const int id = net.addLayer(name, "Convolution", lp);
  net.connect(input, 0, id, 0);
  return id;
}

int add_layer(cv::dnn::Net& net, const std::string& name, const std::string& type, std::vector<int> inputs) {
  cv::dnn::LayerParams lp;
  if (type == "Concat") lp.set("axis", 1);
  if (type == "Eltwise") lp.set("operation", "sum");
  const int id = net.addLayer(name, type, lp);
  for (size_t i = 0; i < inputs.size(); ++i) net.connect(inputs[i], 0, id, static_cast<int>(i));
  return id;
}

cv::dnn::Net zerodce_dnn(const WeightFile& w) {
  cv::dnn::Net net;
  const auto conv_relu = [&](const std::string& name, int in, int cin) {
    return add_layer(net, name + "_relu", "ReLU", {add_conv(net, w, name, in, cin, 32)});
  };
  const int x1 = conv_relu("e_conv1", 0, 3), x2 = conv_relu("e_conv2", x1, 32), x3 = conv_relu("e_conv3", x2, 32);
  const int x4 = conv_relu("e_conv4", x3, 32);
  const int x5 = conv_relu("e_conv5", add_layer(net, "cat5", "Concat", {x3, x4}), 64);
  const int x6 = conv_relu("e_conv6", add_layer(net, "cat6", "Concat", {x2, x5}), 64);
  add_layer(net, "tanh", "TanH", {add_conv(net, w, "e_conv7", add_layer(net, "cat7", "Concat", {x1, x6}), 64, 24)});
  return net;
}

cv::dnn::Net sci_dnn(const WeightFile& w) {
  cv::dnn::Net net;
  const int f0 = add_layer(net, "in_relu", "ReLU", {add_conv(net, w, "enhance.in_conv.0", 0, 3, 3)});
  cv::dnn::LayerParams bn;
  bn.set("eps", 1e-5f);
  bn.set("has_weight", true);
  bn.set("has_bias", true);
  const auto t = [&](const char* n) {
    const auto v = w.tensor(std::string("enhance.conv.1.") + n, {3});
    return cv::Mat(1, 3, CV_32F, const_cast<float*>(v.data())).clone();
  };
  bn.blobs = {t("running_mean"), t("running_var"), t("weight"), t("bias")};
  const int conv = add_conv(net, w, "enhance.conv.0", f0, 3, 3);
  const int norm = net.addLayer("bn", "BatchNorm", bn);
  net.connect(conv, 0, norm, 0);
  const int f1 = add_layer(net, "add", "Eltwise", {f0, add_layer(net, "bn_relu", "ReLU", {norm})});
  add_layer(net, "sigmoid", "Sigmoid", {add_conv(net, w, "enhance.out_conv.0", f1, 3, 3)});
  return net;
}

void BM_OpenCvDnn(benchmark::State& state, const std::string& model) {
  cv::dnn::Net net;
  try {
    const WeightFile w = WeightFile::load(shared_dir() / "models" / (model + ".json"));
    net = model == "zerodce" ? zerodce_dnn(w) : sci_dnn(w);
  } catch (const std::exception& ex) {
    state.SkipWithError(ex.what());
    return;
  }
  cv::Mat blob;
  cv::dnn::blobFromImage(dark_frame(), blob, 1.0 / 255.0);
  blob = cv::repeat(blob.reshape(1, 1), 3, 1).reshape(1, {1, 3, 480, 640});
  net.setInput(blob);
  net.forward();
  for (auto _ : state) {
    net.setInput(blob);
    benchmark::DoNotOptimize(net.forward().data);
  }
  state.SetLabel("network only");
}

const int kRegistered = [] {
  const std::vector<std::string> specs{
      "auto", "none", "gamma:2", "gamma:4", "hist", "clahe",
      "sci:easy", "sci:medium", "sci:difficult", "zerodcepp:scale=12", "zerodcepp:scale=8", "zerodce", "learned:darkslam_gan",
      "none+denoise=bilateral", "none+denoise=guided", "none+denoise=nlm", "none+denoise=temporal",
      "sci:medium+denoise=bilateral", "sci:medium+denoise=temporal"};
  for (const auto& spec : specs) {
    auto* b = benchmark::RegisterBenchmark(spec.c_str(), BM_Enhance, spec)->Unit(benchmark::kMillisecond)->UseRealTime();
    if (spec == "zerodce" || spec.find("nlm") != std::string::npos) b->MinTime(2.0);
  }
  const fs::path onnx = shared_dir() / "models" / "test" / "egan_like_w4.onnx";
  for (const std::string spec : {"auto", "sci:medium", "sci:medium+denoise=bilateral", "learned:darkslam_gan"}) {
    benchmark::RegisterBenchmark((spec + " (extreme frame)").c_str(), BM_EnhanceExtreme, spec)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
  const std::string onnx_spec = "onnx:" + onnx.string() + ",preset=enlightengan";
  benchmark::RegisterBenchmark("onnx:egan_like_w4.onnx,preset=enlightengan", BM_Enhance, onnx_spec)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime()
      ->Iterations(3);
  benchmark::RegisterBenchmark("opencv-dnn:zerodce", BM_OpenCvDnn, std::string("zerodce"))
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime()
      ->Iterations(3);
  benchmark::RegisterBenchmark("opencv-dnn:sci_medium", BM_OpenCvDnn, std::string("sci_medium"))
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  return 0;
}();

}  // namespace

BENCHMARK_MAIN();
