// Enhancer specs ("sci:medium", "auto:target=0.12,lit=0.1", "clahe+denoise=bilateral", ...) and
// the learned models' weight files. The input before its first NUL is the spec; when there are
// bytes after it, the spec's text becomes the manifest model.json and the bytes its weights
// model.f32.bin, loaded as "learned:model". Made enhancers run on a small frame.
#include <opencv2/core.hpp>

#include "enhance/enhancer.h"
#include "enhance/weights.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace darkslam;
  const auto parts = fuzz::split_at_nul(std::span(data, size));
  const auto models = fuzz::scratch() / "models";
  std::filesystem::remove_all(models);
  std::filesystem::create_directories(models);
  std::string spec(parts.text);
  // A spec may name a file (onnx:PATH); files outside the scratch folder (/dev/zero, a FIFO)
  // are the file system's business, not the parser's: fuzz_onnx reads ONNX files.
  if (spec.find('/') != std::string::npos) return 0;
  if (!parts.rest.empty()) {
    fuzz::write_file(models / "model.json",
                     std::span(reinterpret_cast<const uint8_t*>(parts.text.data()), parts.text.size()));
    fuzz::write_file(models / "model.f32.bin", parts.rest);
    fuzz::expect_clear_error_at_most([&] { enhance::WeightFile::load(models / "model.json"); });
    spec = "learned:model";
  }
  static const cv::Mat frame = [] {
    cv::Mat m(24, 32, CV_8UC1);
    for (int r = 0; r < m.rows; ++r)
      for (int c = 0; c < m.cols; ++c) m.at<uint8_t>(r, c) = static_cast<uint8_t>((r * 7 + c * 13) % 40);
    return m;
  }();
  fuzz::expect_clear_error_at_most([&] {
    enhance::EnhancerOptions o;
    o.models_dir = models;
    const auto e = enhance::make_enhancer(spec, o);
    enhance::EnhanceOutput out;
    e->apply(frame, out);
    e->apply_at(frame, 33'000'000, out);
  });
  return 0;
}
