// SCI, Self-Calibrated Illumination (Ma et al., CVPR 2022), inference part: a 3-channel
// illumination estimator
//   f = ReLU(conv(x)); f = f + ReLU(BN(conv(f))); i = clamp(sigmoid(conv(f)) + x, 1e-4, 1)
// and the Retinex division y = clamp(x / i, 0, 1). The calibration module only trains.
#include <algorithm>
#include <array>

#include <opencv2/core.hpp>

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

  // The image is cut into bands of rows that run through all layers while they are in cache;
  // each band recomputes the 1-2 rows of the earlier layers that its 3x3 convolutions need
  // beyond its edges (~6% more arithmetic, one parallel region per frame instead of five).
  void run(const cv::Mat& in, const OutputRows& out) override {
    const int h = in.rows;
    out.prepare(h, in.cols);
    const int chunks = std::clamp(cv::getNumThreads() * 2, 1, (h + kBand - 1) / kBand);
    if (static_cast<int>(work_.size()) < chunks) work_.resize(static_cast<size_t>(chunks));
    cv::parallel_for_(
        cv::Range(0, chunks),
        [&](const cv::Range& r) {
          for (int chunk = r.start; chunk < r.end; ++chunk) {
            const int first = h * chunk / chunks, last = h * (chunk + 1) / chunks;
            for (int a = first; a < last; a += kBand) run_band(in, a, std::min(a + kBand, last), work_[chunk], out);
          }
        },
        chunks);
  }

 private:
  static constexpr int kBand = 24;  // rows per band
  static constexpr int kHalo = 3;   // three 3x3 layers: rows needed above and below a band

  // Buffers of one band; local row r is image row (band start - kHalo + r).
  struct Work {
    nn::FeatureMap x, f0, f1, s;
    std::array<std::vector<float>, 3> result;
  };

  // Output rows [a, b).
  void run_band(const cv::Mat& in, int a, int b, Work& wk, const OutputRows& out) const {
    const int h = in.rows, w = in.cols, n = kBand + 2 * kHalo, base = a - kHalo;
    const bool gray = in.channels() == 1;
    wk.x.resize(gray ? 1 : 3, n, w);
    for (auto* m : {&wk.f0, &wk.f1, &wk.s}) m->resize(kChannels, n, w);
    // Each layer computes image rows [a - margin, b + margin) clipped to the image; every other
    // local row is zero (the layer's padding beyond the image, and nothing stale).
    const auto span = [&](int margin) { return std::pair{std::max(a - margin, 0) - base, std::min(b + margin, h) - base}; };
    const auto clear_outside = [&](nn::FeatureMap& m, std::pair<int, int> rows) {
      m.zero_rows(0, rows.first);
      m.zero_rows(rows.second, n);
    };
    const auto xs = span(3), f0s = span(2), f1s = span(1), ss = span(0);
    clear_outside(wk.x, xs);
    clear_outside(wk.f0, f0s);
    clear_outside(wk.f1, f1s);
    const float* lut = detail::unit_lut();
    for (int r = xs.first; r < xs.second; ++r) {
      const uint8_t* src = in.ptr<uint8_t>(base + r);
      if (gray) {
        float* d = wk.x.row(0, r);
        for (int i = 0; i < w; ++i) d[i] = lut[src[i]];
      } else {
        float* d[3] = {wk.x.row(0, r), wk.x.row(1, r), wk.x.row(2, r)};
        for (int i = 0; i < w; ++i) {
          d[0][i] = lut[src[3 * i + 2]];  // R
          d[1][i] = lut[src[3 * i + 1]];
          d[2][i] = lut[src[3 * i + 0]];
        }
      }
    }
    using nn::Activation;
    (gray ? in_conv_gray_ : in_conv_).run_rows(wk.x.planes(), wk.f0, Activation::Relu, nullptr, f0s.first, f0s.second);
    block_.run_rows(wk.f0.planes(), wk.f1, Activation::Relu, &wk.f0, f1s.first, f1s.second);
    out_conv_.run_rows(wk.f1.planes(), wk.s, Activation::Sigmoid, nullptr, ss.first, ss.second);

    const auto& px = nn::kernels().pixels;
    for (auto& c : wk.result) c.resize(static_cast<size_t>(w));
    for (int r = ss.first; r < ss.second; ++r) {
      for (int c = 0; c < 3; ++c) px.retinex(wk.x.row(gray ? 0 : c, r), wk.s.row(c, r), w, wk.result[c].data());
      out.put(base + r, wk.result[0].data(), wk.result[1].data(), wk.result[2].data(), w);
    }
  }

  std::string level_;
  nn::Conv in_conv_, in_conv_gray_, block_, out_conv_;
  std::vector<Work> work_;
};

}  // namespace

std::unique_ptr<LearnedModel> make_sci(const WeightFile& weights, const std::string& level) {
  return std::make_unique<Sci>(weights, level);
}

}  // namespace darkslam::enhance
