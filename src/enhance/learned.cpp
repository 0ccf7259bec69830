#include "enhance/learned.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <array>
#include <cmath>

#include "common/error.h"
#include "enhance/methods.h"
#include "enhance/nn_kernels.h"

namespace darkslam::enhance {

void OutputRows::prepare(int height, int width) const {
  if (bgr8) bgr8->create(height, width, CV_8UC3);
  if (rgb32) rgb32->create(height, width, CV_32FC3);
}

void OutputRows::put(int y, const float* r, const float* g, const float* b, int width) const {
  if (bgr8) {
    const auto& px = nn::kernels().pixels;
    const float offset = rounding == Rounding::Nearest ? 0.5f : 0.0f;
    thread_local std::vector<uint8_t> bytes;
    bytes.resize(3 * static_cast<size_t>(width));
    uint8_t* planes[3] = {bytes.data(), bytes.data() + width, bytes.data() + 2 * width};
    px.to_u8(b, offset, width, planes[0]);
    px.to_u8(g, offset, width, planes[1]);
    px.to_u8(r, offset, width, planes[2]);
    const cv::Mat channels[3] = {cv::Mat(1, width, CV_8U, planes[0]), cv::Mat(1, width, CV_8U, planes[1]),
                                 cv::Mat(1, width, CV_8U, planes[2])};
    cv::Mat dst(1, width, CV_8UC3, bgr8->ptr<uint8_t>(y));
    cv::merge(channels, 3, dst);
  }
  if (rgb32) {
    float* dst = rgb32->ptr<float>(y);
    for (int x = 0; x < width; ++x) {
      dst[3 * x + 0] = r[x];
      dst[3 * x + 1] = g[x];
      dst[3 * x + 2] = b[x];
    }
  }
}

namespace detail {

const float* unit_lut() {
  static const std::array<float, 256> lut = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) t[i] = static_cast<float>(i / 255.0);
    return t;
  }();
  return lut.data();
}

void load_input(const cv::Mat& in, nn::FeatureMap& x) {
  const bool gray = in.channels() == 1;
  x.resize(gray ? 1 : 3, in.rows, in.cols);
  const float* lut = unit_lut();
  nn::for_rows(in.rows, [&](int y0, int y1) {
    for (int y = y0; y < y1; ++y) {
      const uint8_t* src = in.ptr<uint8_t>(y);
      if (gray) {
        float* d = x.row(0, y);
        for (int i = 0; i < in.cols; ++i) d[i] = lut[src[i]];
      } else {
        float* r = x.row(0, y);
        float* g = x.row(1, y);
        float* b = x.row(2, y);
        for (int i = 0; i < in.cols; ++i) {
          b[i] = lut[src[3 * i + 0]];
          g[i] = lut[src[3 * i + 1]];
          r[i] = lut[src[3 * i + 2]];
        }
      }
    }
  });
}

nn::Conv load_conv(const WeightFile& w, const std::string& prefix, int cin, int cout, int k) {
  return nn::Conv(cin, cout, k, w.tensor(prefix + ".weight", {cout, cin, k, k}), w.tensor(prefix + ".bias", {cout}));
}

}  // namespace detail

namespace {

class LearnedEnhancer : public Enhancer {
 public:
  explicit LearnedEnhancer(std::unique_ptr<LearnedModel> model) : model_(std::move(model)) {}
  std::string spec() const override { return model_->spec(); }
  void apply(const cv::Mat& in, EnhanceOutput& out) override {
    check_input(in, spec());
    model_->run(in, OutputRows{&color_, nullptr, model_->rounding()});
    cv::cvtColor(color_, gray_, cv::COLOR_BGR2GRAY);
    out.color = color_;
    out.gray = gray_;
  }

 private:
  std::unique_ptr<LearnedModel> model_;
  cv::Mat color_, gray_;
};

}  // namespace

std::unique_ptr<Enhancer> make_learned(std::unique_ptr<LearnedModel> model) {
  return std::make_unique<LearnedEnhancer>(std::move(model));
}

}  // namespace darkslam::enhance
