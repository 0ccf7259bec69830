// SCI, Self-Calibrated Illumination (Ma et al., CVPR 2022), inference part: a 3-channel
// illumination estimator
//   f = ReLU(conv(x)); f = f + ReLU(BN(conv(f))); i = clamp(sigmoid(conv(f)) + x, 1e-4, 1)
// and the Retinex division y = clamp(x / i, 0, 1). The calibration module only trains.
#include <algorithm>
#include <array>

#include "common/error.h"
#include "enhance/learned.h"
#include "enhance/nn_kernels.h"

namespace darkslam::enhance {

namespace {

constexpr int kChannels = 3;
constexpr float kBatchNormEps = 1e-5f;  // PyTorch's default; running variances are ~1e-6

class Sci : public LearnedModel {
 public:
  Sci(const WeightFile& w, std::string level) : level_(std::move(level)) {
    in_conv_ = detail::load_conv(w, "enhance.in_conv.0", 3, kChannels, 3);
    in_conv_gray_ = in_conv_.merged_inputs(3);
    // The network's one block is the module `enhance.conv` itself (blocks.0 shares it).
    block_ = detail::load_conv(w, "enhance.conv.0", kChannels, kChannels, 3);
    const auto bn = [&](const char* name) { return w.tensor(std::string("enhance.conv.1.") + name, {kChannels}); };
    block_.fold_batch_norm(bn("weight"), bn("bias"), bn("running_mean"), bn("running_var"), kBatchNormEps);
    out_conv_ = detail::load_conv(w, "enhance.out_conv.0", kChannels, 3, 3);
  }

  std::string spec() const override { return "sci:level=" + level_; }
  Rounding rounding() const override { return Rounding::Truncate; }

  void run(const cv::Mat& in, const OutputRows& out) override {
    const int h = in.rows, w = in.cols;
    detail::load_input(in, x_);
    f0_.resize(kChannels, h, w);
    f1_.resize(kChannels, h, w);
    s_.resize(3, h, w);
    using nn::Activation;
    (x_.channels() == 1 ? in_conv_gray_ : in_conv_).run(x_.planes(), f0_, Activation::Relu);
    block_.run(f0_.planes(), f1_, Activation::Relu, &f0_);
    out_conv_.run(f1_.planes(), s_, Activation::Sigmoid);

    out.prepare(h, w);
    const auto& px = nn::kernels().pixels;
    nn::for_rows(h, [&](int y0, int y1) {
      std::array<std::vector<float>, 3> v;
      for (auto& c : v) c.resize(static_cast<size_t>(w));
      for (int y = y0; y < y1; ++y) {
        for (int c = 0; c < 3; ++c) px.retinex(x_.row(x_.channels() == 1 ? 0 : c, y), s_.row(c, y), w, v[c].data());
        out.put(y, v[0].data(), v[1].data(), v[2].data(), w);
      }
    });
  }

 private:
  std::string level_;
  nn::Conv in_conv_, in_conv_gray_, block_, out_conv_;
  nn::FeatureMap x_, f0_, f1_, s_;
};

}  // namespace

std::unique_ptr<LearnedModel> make_sci(const WeightFile& weights, const std::string& level) {
  return std::make_unique<Sci>(weights, level);
}

}  // namespace darkslam::enhance
