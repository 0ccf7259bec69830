// ONNX models (onnx:PATH): the file is read by OpenCV's DNN module, which the enhancer wraps
// (a cv::Exception must come out as darkslam::Error naming the file), then run on a small
// frame. OpenCV itself is not instrumented: coverage counts only DarkSLAM's side.
#include <opencv2/core.hpp>

#include "enhance/enhancer.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace darkslam;
  const auto file = fuzz::scratch() / "model.onnx";
  fuzz::write_file(file, std::span(data, size));
  static const cv::Mat frame(24, 32, CV_8UC1, cv::Scalar(20));
  fuzz::expect_clear_error_at_most([&] {
    const auto e = enhance::make_enhancer("onnx:" + file.string());
    enhance::EnhanceOutput out;
    e->apply(frame, out);
  });
  return 0;
}
