// Zero-DCE++ (Li, Guo and Loy, TPAMI 2021): Zero-DCE's topology with depthwise-separable
// convolutions, one 3-channel curve map used for all 8 iterations, and the network run on the
// input downscaled by `scale`:
//   x_down = bilinear(x, 1/scale)            (half-pixel centres, as F.interpolate)
//   r      = tanh(net(x_down))
//   r_full = bilinear(r, to the input size)  (align_corners = True, as UpsamplingBilinear2d)
//   y      = LE^8(x) with LE(x) = x + r_full (x^2 - x)
// The reference code needs sizes that are multiples of `scale`; for other sizes the network
// runs at floor(size / scale) and both resamplings map the whole image onto it (for multiples
// that is exactly the reference).
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>

#include "common/error.h"
#include "enhance/learned.h"
#include "enhance/nn_kernels.h"

namespace darkslam::enhance {

namespace {

constexpr int kChannels = 32;
constexpr int kIterations = 8;

// One CSDN_Tem block: depthwise 3x3 then pointwise 1x1 (no activation between).
struct SeparableConv {
  nn::DepthwiseConv depthwise;
  nn::Conv pointwise;
  SeparableConv() = default;
  SeparableConv(const WeightFile& w, const std::string& prefix, int cin, int cout)
      : depthwise(cin, w.tensor(prefix + ".depth_conv.weight", {cin, 1, 3, 3}), w.tensor(prefix + ".depth_conv.bias", {cin})),
        pointwise(detail::load_conv(w, prefix + ".point_conv", cin, cout, 1)) {}
};

// Bilinear source positions along one axis.
struct Taps {
  std::vector<int> i0, i1;
  std::vector<float> f;  // weight of i1
  void resize(size_t n) {
    i0.resize(n);
    i1.resize(n);
    f.resize(n);
  }
};

// Half-pixel centres (align_corners = False), source clamped at 0 as PyTorch does.
void half_pixel_taps(int in, int out, Taps& t) {
  t.resize(static_cast<size_t>(out));
  const float scale = static_cast<float>(in) / static_cast<float>(out);
  for (int o = 0; o < out; ++o) {
    float src = scale * (static_cast<float>(o) + 0.5f) - 0.5f;
    src = src < 0.0f ? 0.0f : src;
    const int i0 = std::min(static_cast<int>(src), in - 1);
    t.i0[o] = i0;
    t.i1[o] = i0 + (i0 < in - 1 ? 1 : 0);
    t.f[o] = src - static_cast<float>(i0);
  }
}

// Corner-aligned (align_corners = True).
void corner_taps(int in, int out, Taps& t) {
  t.resize(static_cast<size_t>(out));
  const float scale = out > 1 ? static_cast<float>(in - 1) / static_cast<float>(out - 1) : 0.0f;
  for (int o = 0; o < out; ++o) {
    const float src = scale * static_cast<float>(o);
    const int i0 = std::min(static_cast<int>(src), in - 1);
    t.i0[o] = i0;
    t.i1[o] = i0 + (i0 < in - 1 ? 1 : 0);
    t.f[o] = src - static_cast<float>(i0);
  }
}

class ZeroDcePP : public LearnedModel {
 public:
  ZeroDcePP(const WeightFile& w, int scale) : scale_(scale) {
    if (scale < 0) fail("zerodcepp: scale must be >= 0 (0: from the image size), got {}", scale);
    e1_ = SeparableConv(w, "e_conv1", 3, kChannels);
    e2_ = SeparableConv(w, "e_conv2", kChannels, kChannels);
    e3_ = SeparableConv(w, "e_conv3", kChannels, kChannels);
    e4_ = SeparableConv(w, "e_conv4", kChannels, kChannels);
    e5_ = SeparableConv(w, "e_conv5", 2 * kChannels, kChannels);
    e6_ = SeparableConv(w, "e_conv6", 2 * kChannels, kChannels);
    e7_ = SeparableConv(w, "e_conv7", 2 * kChannels, 3);
  }

  std::string spec() const override {
    return spec_.empty() ? "zerodcepp:scale=" + std::to_string(scale_) : spec_;
  }
  void set_spec(std::string spec) { spec_ = std::move(spec); }
  Rounding rounding() const override { return Rounding::Nearest; }

  void run(const cv::Mat& in, const OutputRows& out) override {
    const int h = in.rows, w = in.cols;
    const bool gray = in.channels() == 1;
    const int scale = scale_ > 0 ? scale_ : std::max(1, static_cast<int>(std::lround(std::max(h, w) / kTrainedCells)));
    const int hs = std::max(1, h / scale), ws = std::max(1, w / scale);
    downscale(in, hs, ws);
    network(gray);
    upscale_columns(w);
    corner_taps(hs, h, rows_);

    out.prepare(h, w);
    const float* lut = detail::unit_lut();
    const auto& px = nn::kernels().pixels;
    nn::for_rows(h, [&](int y0, int y1) {
      std::array<std::vector<float>, 3> x, v;
      for (int c = 0; c < 3; ++c) {
        x[c].resize(static_cast<size_t>(w));
        v[c].resize(static_cast<size_t>(w));
      }
      for (int y = y0; y < y1; ++y) {
        const uint8_t* src = in.ptr<uint8_t>(y);
        if (gray) {
          for (int i = 0; i < w; ++i) x[0][i] = lut[src[i]];
        } else {
          for (int i = 0; i < w; ++i) {
            x[0][i] = lut[src[3 * i + 2]];  // R
            x[1][i] = lut[src[3 * i + 1]];
            x[2][i] = lut[src[3 * i + 0]];
          }
        }
        const float f = rows_.f[y];
        for (int c = 0; c < 3; ++c) {
          const float* ra = wide_.ptr<float>(c * hs + rows_.i0[y]);
          const float* rb = wide_.ptr<float>(c * hs + rows_.i1[y]);
          px.curve_shared(x[gray ? 0 : c].data(), ra, rb, f, kIterations, w, v[c].data());
        }
        out.put(y, v[0].data(), v[1].data(), v[2].data(), w);
      }
    });
  }

 private:
  // x_down: the input at hs x ws (RGB planes, or one plane for gray).
  void downscale(const cv::Mat& in, int hs, int ws) {
    const bool gray = in.channels() == 1;
    x_.resize(gray ? 1 : 3, hs, ws);
    const float* lut = detail::unit_lut();
    if (hs == in.rows && ws == in.cols) {
      detail::load_input(in, x_);
      return;
    }
    half_pixel_taps(in.rows, hs, down_rows_);
    half_pixel_taps(in.cols, ws, down_cols_);
    const int channels = in.channels();
    for (int c = 0; c < x_.channels(); ++c) {
      const int byte = gray ? 0 : 2 - c;
      for (int y = 0; y < hs; ++y) {
        const uint8_t* a = in.ptr<uint8_t>(down_rows_.i0[y]);
        const uint8_t* b = in.ptr<uint8_t>(down_rows_.i1[y]);
        const float fy = down_rows_.f[y];
        float* d = x_.row(c, y);
        for (int x = 0; x < ws; ++x) {
          const int j0 = down_cols_.i0[x] * channels + byte, j1 = down_cols_.i1[x] * channels + byte;
          const float fx = down_cols_.f[x];
          const float top = (1.0f - fx) * lut[a[j0]] + fx * lut[a[j1]];
          const float bottom = (1.0f - fx) * lut[b[j0]] + fx * lut[b[j1]];
          d[x] = (1.0f - fy) * top + fy * bottom;
        }
      }
    }
  }

  void network(bool gray) {
    const int hs = x_.height(), ws = x_.width();
    for (auto* m : {&x1_, &x2_, &x3_, &x4_, &x5_, &x6_}) m->resize(kChannels, hs, ws);
    dw32_.resize(kChannels, hs, ws);
    dw64_.resize(2 * kChannels, hs, ws);
    dw3_.resize(3, hs, ws);
    r_.resize(3, hs, ws);
    using nn::Activation;
    const auto cat = [](const nn::FeatureMap& a, const nn::FeatureMap& b) {
      auto planes = a.planes();
      const auto more = b.planes();
      planes.insert(planes.end(), more.begin(), more.end());
      return planes;
    };
    // A gray input is one plane standing for R = G = B.
    std::vector<const float*> in = x_.planes();
    if (gray) in = {in[0], in[0], in[0]};
    const auto block = [](const SeparableConv& s, const std::vector<const float*>& src, nn::FeatureMap& tmp,
                          nn::FeatureMap& dst, Activation act) {
      s.depthwise.run(src, tmp, Activation::None);
      s.pointwise.run(tmp.planes(), dst, act);
    };
    block(e1_, in, dw3_, x1_, Activation::Relu);
    block(e2_, x1_.planes(), dw32_, x2_, Activation::Relu);
    block(e3_, x2_.planes(), dw32_, x3_, Activation::Relu);
    block(e4_, x3_.planes(), dw32_, x4_, Activation::Relu);
    block(e5_, cat(x3_, x4_), dw64_, x5_, Activation::Relu);
    block(e6_, cat(x2_, x5_), dw64_, x6_, Activation::Relu);
    block(e7_, cat(x1_, x6_), dw64_, r_, Activation::Tanh);
  }

  // The curve map resampled along x to the full width: wide_ row (c * hs + y) is channel c,
  // small row y.
  void upscale_columns(int w) {
    const int hs = r_.height(), ws = r_.width();
    corner_taps(ws, w, cols_);
    wide_.create(3 * hs, w, CV_32F);
    for (int c = 0; c < 3; ++c) {
      for (int y = 0; y < hs; ++y) {
        const float* s = r_.row(c, y);
        float* d = wide_.ptr<float>(c * hs + y);
        for (int x = 0; x < w; ++x) d[x] = s[cols_.i0[x]] * (1.0f - cols_.f[x]) + s[cols_.i1[x]] * cols_.f[x];
      }
    }
  }

  // The trained models' network width: 320-px images at 1/6 (darkslam train-enhancer's defaults).
  static constexpr double kTrainedCells = 320.0 / 6.0;
  int scale_;
  std::string spec_;
  SeparableConv e1_, e2_, e3_, e4_, e5_, e6_, e7_;
  nn::FeatureMap x_, x1_, x2_, x3_, x4_, x5_, x6_, dw3_, dw32_, dw64_, r_;
  Taps down_rows_, down_cols_, rows_, cols_;
  cv::Mat wide_;
};

}  // namespace

std::unique_ptr<LearnedModel> make_zerodcepp(const WeightFile& weights, int scale) {
  return std::make_unique<ZeroDcePP>(weights, scale);
}

std::unique_ptr<LearnedModel> make_trained_curve_model(const std::string& model, int scale) {
  std::filesystem::path manifest(model);
  if (manifest.extension() != ".json") {
    manifest = shipped_model_path(model);
    if (manifest.empty()) {
      fail("learned:{}: no shipped model of that name (data/models/{}.json); give a path to MODEL.json", model, model);
    }
  }
  std::error_code ec;
  if (!std::filesystem::is_regular_file(manifest, ec)) fail("learned:{}: {} does not exist", model, manifest.string());
  const WeightFile w = WeightFile::load(manifest);
  if (w.model() != "darkslam-curve-gan") {
    fail("learned:{}: {} holds a '{}' model, expected one written by darkslam train-enhancer (darkslam-curve-gan)", model,
         manifest.string(), w.model());
  }
  auto m = std::make_unique<ZeroDcePP>(w, scale);
  m->set_spec("learned:" + model + (scale > 0 ? ",scale=" + std::to_string(scale) : ""));
  return m;
}

}  // namespace darkslam::enhance
