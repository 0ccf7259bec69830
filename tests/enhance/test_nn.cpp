// The convolution kernels against a direct transcription of PyTorch's Conv2d (zero padding),
// on odd sizes that exercise the row tails, for every kernel set this CPU can run.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "common/error.h"
#include "enhance/nn.h"

using namespace darkslam;
using namespace darkslam::enhance::nn;

namespace {

struct Tensor {
  int c, h, w;
  std::vector<float> v;
  float at(int ci, int y, int x) const {
    return (y < 0 || y >= h || x < 0 || x >= w) ? 0.0f : v[(static_cast<size_t>(ci) * h + y) * w + x];
  }
};

Tensor random_tensor(int c, int h, int w, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  Tensor t{c, h, w, std::vector<float>(static_cast<size_t>(c) * h * w)};
  for (float& x : t.v) x = u(rng);
  return t;
}

std::vector<float> random_vector(size_t n, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-0.5f, 0.5f);
  std::vector<float> v(n);
  for (float& x : v) x = u(rng);
  return v;
}

float activate(float v, Activation a) {
  switch (a) {
    case Activation::None:
      return v;
    case Activation::Relu:
      return std::max(v, 0.0f);
    case Activation::Tanh:
      return std::tanh(v);
    case Activation::Sigmoid:
      return 1.0f / (1.0f + std::exp(-v));
  }
  return v;
}

void fill(FeatureMap& m, const Tensor& t) {
  m.resize(t.c, t.h, t.w);
  for (int c = 0; c < t.c; ++c)
    for (int y = 0; y < t.h; ++y)
      for (int x = 0; x < t.w; ++x) m.row(c, y)[x] = t.at(c, y, x);
}

double max_diff(const FeatureMap& m, const Tensor& t) {
  double d = 0;
  for (int c = 0; c < t.c; ++c)
    for (int y = 0; y < t.h; ++y)
      for (int x = 0; x < t.w; ++x) d = std::max(d, static_cast<double>(std::fabs(m.row(c, y)[x] - t.at(c, y, x))));
  return d;
}

// Largest |m - t| / (1 + |t|): float rounding relative to the size of the values.
double max_relative_diff(const FeatureMap& m, const Tensor& t) {
  double d = 0;
  for (int c = 0; c < t.c; ++c)
    for (int y = 0; y < t.h; ++y)
      for (int x = 0; x < t.w; ++x) {
        const double r = t.at(c, y, x);
        d = std::max(d, std::fabs(m.row(c, y)[x] - r) / (1.0 + std::fabs(r)));
      }
  return d;
}

// The border around every plane must still be zero.
bool borders_zero(const FeatureMap& m) {
  for (int c = 0; c < m.channels(); ++c) {
    for (int x = -1; x <= m.width(); ++x) {
      if (m.row(c, -1)[x] != 0.0f || m.row(c, m.height())[x] != 0.0f) return false;
    }
    for (int y = 0; y < m.height(); ++y) {
      if (m.row(c, y)[-1] != 0.0f || m.row(c, y)[m.width()] != 0.0f) return false;
    }
  }
  return true;
}

Tensor reference_conv(const Tensor& in, const std::vector<float>& w, const std::vector<float>& b, int cout, int k,
                      Activation act, const Tensor* residual) {
  Tensor out{cout, in.h, in.w, std::vector<float>(static_cast<size_t>(cout) * in.h * in.w)};
  const int r = k / 2;
  for (int o = 0; o < cout; ++o)
    for (int y = 0; y < in.h; ++y)
      for (int x = 0; x < in.w; ++x) {
        double s = b[o];
        for (int c = 0; c < in.c; ++c)
          for (int ky = 0; ky < k; ++ky)
            for (int kx = 0; kx < k; ++kx)
              s += w[((static_cast<size_t>(o) * in.c + c) * k + ky) * k + kx] * in.at(c, y + ky - r, x + kx - r);
        float v = activate(static_cast<float>(s), act);
        if (residual) v += residual->at(o, y, x);
        out.v[(static_cast<size_t>(o) * in.h + y) * in.w + x] = v;
      }
  return out;
}

std::vector<std::string> supported_isas() {
  std::vector<std::string> out{"baseline"};
  if (kernel_isa() == "avx2" || kernel_isa() == "avx512") out.push_back("avx2");
  if (kernel_isa() == "avx512") out.push_back("avx512");
  return out;
}

// Restores the best kernel set when a test that forces one ends.
struct IsaGuard {
  std::string best = kernel_isa();
  ~IsaGuard() { force_kernel_isa(best); }
};

}  // namespace

TEST(NeuralKernels, ConvolutionsMatchTheDefinition) {
  IsaGuard guard;
  std::mt19937 rng(7);
  struct Case {
    int cin, cout, k, h, w;
    Activation act;
    bool residual;
  };
  const std::vector<Case> cases{{3, 32, 3, 9, 37, Activation::Relu, false},  {32, 24, 3, 5, 16, Activation::Tanh, false},
                                {5, 11, 3, 7, 3, Activation::Sigmoid, false}, {3, 3, 3, 4, 21, Activation::Relu, true},
                                {64, 3, 1, 6, 19, Activation::None, false},   {7, 17, 1, 3, 40, Activation::Relu, false}};
  for (const std::string& isa : supported_isas()) {
    force_kernel_isa(isa);
    for (const Case& c : cases) {
      SCOPED_TRACE(isa + " cin " + std::to_string(c.cin) + " cout " + std::to_string(c.cout) + " k " +
                   std::to_string(c.k) + " " + std::to_string(c.h) + "x" + std::to_string(c.w));
      const Tensor in = random_tensor(c.cin, c.h, c.w, rng);
      const auto w = random_vector(static_cast<size_t>(c.cout) * c.cin * c.k * c.k, rng);
      const auto b = random_vector(static_cast<size_t>(c.cout), rng);
      const Tensor res = random_tensor(c.cout, c.h, c.w, rng);
      FeatureMap in_map, res_map, out_map(c.cout, c.h, c.w);
      fill(in_map, in);
      fill(res_map, res);
      const Conv conv(c.cin, c.cout, c.k, w, b);
      conv.run(in_map.planes(), out_map, c.act, c.residual ? &res_map : nullptr);
      EXPECT_LT(max_diff(out_map, reference_conv(in, w, b, c.cout, c.k, c.act, c.residual ? &res : nullptr)), 2e-5);
      EXPECT_TRUE(borders_zero(out_map));
    }
  }
}

TEST(NeuralKernels, DepthwiseMatchesTheDefinition) {
  IsaGuard guard;
  std::mt19937 rng(11);
  for (const std::string& isa : supported_isas()) {
    force_kernel_isa(isa);
    SCOPED_TRACE(isa);
    const Tensor in = random_tensor(6, 5, 23, rng);
    const auto w = random_vector(6 * 9, rng);
    const auto b = random_vector(6, rng);
    FeatureMap in_map, out_map(6, 5, 23);
    fill(in_map, in);
    DepthwiseConv(6, w, b).run(in_map.planes(), out_map, Activation::Relu);
    Tensor ref{6, 5, 23, std::vector<float>(6 * 5 * 23)};
    for (int c = 0; c < 6; ++c)
      for (int y = 0; y < 5; ++y)
        for (int x = 0; x < 23; ++x) {
          float s = b[c];
          for (int ky = 0; ky < 3; ++ky)
            for (int kx = 0; kx < 3; ++kx) s += w[c * 9 + ky * 3 + kx] * in.at(c, y + ky - 1, x + kx - 1);
          ref.v[(static_cast<size_t>(c) * 5 + y) * 23 + x] = std::max(s, 0.0f);
        }
    EXPECT_LT(max_diff(out_map, ref), 1e-5);
    EXPECT_TRUE(borders_zero(out_map));
  }
}

TEST(NeuralKernels, BatchNormFoldingAndMergedInputs) {
  std::mt19937 rng(3);
  const Tensor gray = random_tensor(1, 6, 20, rng);
  Tensor rgb{3, 6, 20, {}};
  for (int c = 0; c < 3; ++c) rgb.v.insert(rgb.v.end(), gray.v.begin(), gray.v.end());
  const auto w = random_vector(4 * 3 * 9, rng);
  const auto b = random_vector(4, rng);
  Conv conv(3, 4, 3, w, b);
  // BN(y) = (y - mean) / sqrt(var + eps) * gamma + beta
  const std::vector<float> gamma{1.5f, -0.5f, 2.0f, 1.0f}, beta{0.1f, 0.2f, -0.3f, 0.0f}, mean{0.05f, -0.1f, 0.2f, 0.0f},
      var{1e-6f, 0.5f, 2.0f, 1.0f};
  conv.fold_batch_norm(gamma, beta, mean, var, 1e-5f);
  Tensor ref = reference_conv(rgb, w, b, 4, 3, Activation::None, nullptr);
  for (int o = 0; o < 4; ++o)
    for (size_t i = 0; i < 6 * 20; ++i) {
      float& v = ref.v[o * 120 + i];
      v = (v - mean[o]) / std::sqrt(var[o] + 1e-5f) * gamma[o] + beta[o];
    }
  FeatureMap rgb_map, gray_map, out(4, 6, 20), out_gray(4, 6, 20);
  fill(rgb_map, rgb);
  fill(gray_map, gray);
  // var = 1e-6 scales the first output by ~300: compare relative to the values.
  conv.run(rgb_map.planes(), out, Activation::None);
  EXPECT_LT(max_relative_diff(out, ref), 1e-5);
  conv.merged_inputs(3).run(gray_map.planes(), out_gray, Activation::None);
  EXPECT_LT(max_relative_diff(out_gray, ref), 1e-5);
}

TEST(NeuralKernels, ShapeErrors) {
  const std::vector<float> w(2 * 3 * 9), b(2);
  EXPECT_THROW(Conv(3, 2, 5, w, b), Error);
  EXPECT_THROW(Conv(3, 3, 3, w, b), Error);
  const Conv conv(3, 2, 3, w, b);
  FeatureMap in(2, 4, 4), out(2, 4, 4);
  EXPECT_THROW(conv.run(in.planes(), out, Activation::None), Error);
  EXPECT_THROW(force_kernel_isa("avx9000"), Error);
}
