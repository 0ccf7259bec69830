// The few neural-network pieces the learned enhancers need, on planar float feature maps:
// 3x3 and 1x1 convolutions (stride 1, zero padding), depthwise 3x3 convolutions, fused
// activations and a residual add. Layers take their inputs as a list of channel planes, so a
// concatenation (torch.cat along channels) costs nothing.
//
// The inner loops are compiled three times (baseline x86-64, AVX2+FMA, AVX-512) and picked at
// run time from what the CPU supports (nn_kernels.inl); rows are spread over the cores with
// cv::parallel_for_. Results agree with PyTorch's float32 to rounding (~1e-6).
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace darkslam::enhance::nn {

enum class Activation { None, Relu, Tanh, Sigmoid };

// C planes of H x W floats. Every plane has a zero border of at least one pixel on each side
// (kept zero: layers write the interior only), rows start 64-byte aligned.
class FeatureMap {
 public:
  FeatureMap() = default;
  FeatureMap(int channels, int height, int width) { resize(channels, height, width); }
  FeatureMap(FeatureMap&&) noexcept = default;
  FeatureMap& operator=(FeatureMap&&) noexcept = default;

  // Keeps the allocation (and its already-touched pages) when the shape does not change.
  void resize(int channels, int height, int width);

  int channels() const { return channels_; }
  int height() const { return height_; }
  int width() const { return width_; }
  // Floats between the starts of two rows.
  std::ptrdiff_t stride() const { return stride_; }
  // Pixel (x = 0, y) of channel c; x in [-1, width] and y in [-1, height] are valid (border).
  float* row(int c, int y) { return data_.get() + c * plane_ + (y + 1) * stride_ + kLeftPad; }
  const float* row(int c, int y) const { return data_.get() + c * plane_ + (y + 1) * stride_ + kLeftPad; }
  // Channel planes [first, first + count) as layer inputs.
  std::vector<const float*> planes(int first = 0, int count = -1) const;

  static constexpr int kLeftPad = 16;  // floats left of x = 0 (keeps interior rows aligned)

 private:
  struct Free {
    void operator()(float* p) const;
  };
  int channels_ = 0, height_ = 0, width_ = 0;
  std::ptrdiff_t stride_ = 0, plane_ = 0;
  size_t capacity_ = 0;
  std::unique_ptr<float[], Free> data_;
};

// Conv2d(cin, cout, k, padding = k / 2) with weights in PyTorch layout [cout][cin][k][k].
class Conv {
 public:
  Conv() = default;
  Conv(int cin, int cout, int kernel, std::span<const float> weight, std::span<const float> bias);
  int cin() const { return cin_; }
  int cout() const { return cout_; }
  int kernel() const { return k_; }
  // Folds an eval-mode BatchNorm2d that follows this conv into its weights and bias.
  void fold_batch_norm(std::span<const float> gamma, std::span<const float> beta, std::span<const float> mean,
                       std::span<const float> var, float eps);
  // The same conv on an input whose `group` consecutive channels are always equal (gray
  // replicated to R = G = B): their weights are summed, so it reads one plane per group.
  Conv merged_inputs(int group) const;

  // out[c] = act(conv(in)) (+ residual[c] when given, added after the activation).
  // `in` lists cin planes of size out.height() x out.width(); `out` must have cout channels.
  void run(std::span<const float* const> in, FeatureMap& out, Activation act,
           const FeatureMap* residual = nullptr) const;

 private:
  int choose_block() const;
  void pack();
  int cin_ = 0, cout_ = 0, k_ = 0;
  std::vector<float> weight_;  // PyTorch layout, kept for folding and merging
  std::vector<float> bias_;
  std::vector<float> packed_;       // kernel layout (see nn_kernels.inl)
  int packed_block_ = 0;            // output channels per block it was packed for
  std::vector<float> packed_bias_;  // padded to whole output blocks
};

// Depthwise Conv2d(c, c, 3, padding = 1, groups = c), weights [c][1][3][3].
class DepthwiseConv {
 public:
  DepthwiseConv() = default;
  DepthwiseConv(int channels, std::span<const float> weight, std::span<const float> bias);
  int channels() const { return channels_; }
  void run(std::span<const float* const> in, FeatureMap& out, Activation act) const;

 private:
  int channels_ = 0;
  std::vector<float> weight_, bias_;
};

// Runs body(y0, y1) over row stripes of [0, height) on all cores (cv::parallel_for_).
void for_rows(int height, const std::function<void(int y0, int y1)>& body);

// Which kernel set runs: "avx512", "avx2" or "baseline" (the best this CPU supports).
std::string kernel_isa();
// Uses a lower kernel set (tests, benchmarks); Error for an unknown one or one this CPU lacks.
// Layers pack their weights for the set active when they are built: build them afterwards.
void force_kernel_isa(const std::string& isa);

}  // namespace darkslam::enhance::nn
