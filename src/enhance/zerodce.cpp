// Zero-DCE (Guo et al., CVPR 2020): a 7-layer CNN (32 channels, 3x3, ReLU, symmetric skip
// concatenations) predicts 8 per-pixel curve maps of 3 channels (tanh); the image goes through
// the light-enhancement curve LE(x) = x + r (x^2 - x) eight times (paper, Eq. 4).
#include <array>

#include "common/error.h"
#include "enhance/learned.h"
#include "enhance/nn_kernels.h"

namespace darkslam::enhance {

namespace {

constexpr int kChannels = 32;
constexpr int kIterations = 8;

class ZeroDce : public LearnedModel {
 public:
  explicit ZeroDce(const WeightFile& w) {
    conv1_ = detail::load_conv(w, "e_conv1", 3, kChannels, 3);
    conv1_gray_ = conv1_.merged_inputs(3);
    conv2_ = detail::load_conv(w, "e_conv2", kChannels, kChannels, 3);
    conv3_ = detail::load_conv(w, "e_conv3", kChannels, kChannels, 3);
    conv4_ = detail::load_conv(w, "e_conv4", kChannels, kChannels, 3);
    conv5_ = detail::load_conv(w, "e_conv5", 2 * kChannels, kChannels, 3);
    conv6_ = detail::load_conv(w, "e_conv6", 2 * kChannels, kChannels, 3);
    conv7_ = detail::load_conv(w, "e_conv7", 2 * kChannels, 3 * kIterations, 3);
  }

  std::string spec() const override { return "zerodce"; }
  Rounding rounding() const override { return Rounding::Nearest; }

  void run(const cv::Mat& in, const OutputRows& out) override {
    const int h = in.rows, w = in.cols;
    detail::load_input(in, x_);
    for (auto* m : {&x1_, &x2_, &x3_, &x4_, &x5_, &x6_}) m->resize(kChannels, h, w);
    r_.resize(3 * kIterations, h, w);

    const auto cat = [](const nn::FeatureMap& a, const nn::FeatureMap& b) {
      auto planes = a.planes();
      const auto more = b.planes();
      planes.insert(planes.end(), more.begin(), more.end());
      return planes;
    };
    using nn::Activation;
    (x_.channels() == 1 ? conv1_gray_ : conv1_).run(x_.planes(), x1_, Activation::Relu);
    conv2_.run(x1_.planes(), x2_, Activation::Relu);
    conv3_.run(x2_.planes(), x3_, Activation::Relu);
    conv4_.run(x3_.planes(), x4_, Activation::Relu);
    conv5_.run(cat(x3_, x4_), x5_, Activation::Relu);
    conv6_.run(cat(x2_, x5_), x6_, Activation::Relu);
    conv7_.run(cat(x1_, x6_), r_, Activation::Tanh);

    out.prepare(h, w);
    const auto& px = nn::kernels().pixels;
    nn::for_rows(h, [&](int y0, int y1) {
      std::array<std::vector<float>, 3> v;
      for (auto& c : v) c.resize(static_cast<size_t>(w));
      for (int y = y0; y < y1; ++y) {
        for (int c = 0; c < 3; ++c) {
          // torch.split(x_r, 3, dim=1): curve k, channel c is plane 3k + c.
          const float* r[kIterations];
          for (int k = 0; k < kIterations; ++k) r[k] = r_.row(3 * k + c, y);
          px.curve_steps(x_.row(x_.channels() == 1 ? 0 : c, y), r, kIterations, w, v[c].data());
        }
        out.put(y, v[0].data(), v[1].data(), v[2].data(), w);
      }
    });
  }

 private:
  nn::Conv conv1_, conv1_gray_, conv2_, conv3_, conv4_, conv5_, conv6_, conv7_;
  nn::FeatureMap x_, x1_, x2_, x3_, x4_, x5_, x6_, r_;
};

}  // namespace

std::unique_ptr<LearnedModel> make_zerodce(const WeightFile& weights) { return std::make_unique<ZeroDce>(weights); }

}  // namespace darkslam::enhance
