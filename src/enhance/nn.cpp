#include "enhance/nn.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iterator>

#include "common/error.h"
#include "enhance/nn_kernels.h"

namespace darkslam::enhance::nn {

namespace {

constexpr size_t kAlign = 64;

std::ptrdiff_t round_up(std::ptrdiff_t v, std::ptrdiff_t m) { return (v + m - 1) / m * m; }

const KernelSet* pick_kernels() {
#ifdef DARKSLAM_NN_X86
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq") &&
      __builtin_cpu_supports("avx512bw")) {
    return &avx512::kernel_set;
  }
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return &avx2::kernel_set;
#endif
  return &baseline::kernel_set;
}

const KernelSet*& active_kernels() {
  static const KernelSet* set = pick_kernels();
  return set;
}

// Rows [0, height) in a few stripes per thread.
template <typename Body>
void parallel_rows(int height, const Body& body) {
  const int stripes = std::min(height, std::max(1, cv::getNumThreads()) * 4);
  cv::parallel_for_(
      cv::Range(0, height),
      [&](const cv::Range& r) { body(r.start, r.end); }, stripes);
}

}  // namespace

const KernelSet& kernels() { return *active_kernels(); }

void for_rows(int height, const std::function<void(int y0, int y1)>& body) { parallel_rows(height, body); }

std::string kernel_isa() { return kernels().isa; }

void force_kernel_isa(const std::string& isa) {
  const KernelSet* best = pick_kernels();
#ifdef DARKSLAM_NN_X86
  const std::vector<const KernelSet*> order{&baseline::kernel_set, &avx2::kernel_set, &avx512::kernel_set};
#else
  const std::vector<const KernelSet*> order{&baseline::kernel_set};
#endif
  const auto rank = [&](const KernelSet* s) { return std::find(order.begin(), order.end(), s) - order.begin(); };
  for (const KernelSet* s : order) {
    if (isa == s->isa) {
      if (rank(s) > rank(best)) fail("this CPU cannot run the {} kernels (best: {})", isa, best->isa);
      active_kernels() = s;
      return;
    }
  }
  fail("unknown kernel set '{}' (expected baseline, avx2 or avx512)", isa);
}

void FeatureMap::Free::operator()(float* p) const { std::free(p); }

void FeatureMap::resize(int channels, int height, int width) {
  if (channels == channels_ && height == height_ && width == width_) return;
  if (channels <= 0 || height <= 0 || width <= 0) fail("feature map of {}x{}x{}: sizes must be positive", channels, height, width);
  // Right of the row: the border pixel, then slack so that a full vector at the last tile
  // stays inside the row.
  const std::ptrdiff_t stride = kLeftPad + round_up(width, 16) + 16;
  const std::ptrdiff_t plane = stride * (height + 2);
  const size_t floats = static_cast<size_t>(plane) * static_cast<size_t>(channels);
  if (floats > capacity_) {
    const size_t bytes = static_cast<size_t>(round_up(static_cast<std::ptrdiff_t>(floats * sizeof(float)), kAlign));
    float* p = static_cast<float*>(std::aligned_alloc(kAlign, bytes));
    if (!p) fail("out of memory for a {}x{}x{} feature map", channels, height, width);
    data_.reset(p);
    capacity_ = floats;
  }
  std::memset(data_.get(), 0, floats * sizeof(float));  // borders are zero from now on
  channels_ = channels, height_ = height, width_ = width;
  stride_ = stride, plane_ = plane;
}

std::vector<const float*> FeatureMap::planes(int first, int count) const {
  if (count < 0) count = channels_ - first;
  std::vector<const float*> out;
  for (int c = first; c < first + count; ++c) out.push_back(row(c, 0));
  return out;
}

Conv::Conv(int cin, int cout, int kernel, std::span<const float> weight, std::span<const float> bias)
    : cin_(cin), cout_(cout), k_(kernel), weight_(weight.begin(), weight.end()), bias_(bias.begin(), bias.end()) {
  if (kernel != 1 && kernel != 3) fail("convolution kernel {} not supported (1 or 3)", kernel);
  if (weight_.size() != static_cast<size_t>(cout) * cin * kernel * kernel || bias_.size() != static_cast<size_t>(cout)) {
    fail("convolution {}->{} k{}: {} weights and {} biases do not fit", cin, cout, kernel, weight_.size(), bias_.size());
  }
  pack();
}

int Conv::choose_block() const {
  const KernelSet& k = kernels();
  for (int b : kBlocks) {
    if (b >= cout_ && b <= k.max_block) return b;
  }
  return k.max_block;
}

void Conv::pack() {
  const int block = choose_block();
  packed_block_ = block;
  const int blocks = (cout_ + block - 1) / block;
  const int taps = k_ * k_;
  packed_.assign(static_cast<size_t>(blocks) * cin_ * taps * block, 0.0f);
  packed_bias_.assign(static_cast<size_t>(blocks) * block, 0.0f);
  for (int o = 0; o < cout_; ++o) {
    const int b = o / block, lane = o % block;
    packed_bias_[o] = bias_[o];
    for (int c = 0; c < cin_; ++c) {
      for (int t = 0; t < taps; ++t) {
        packed_[((static_cast<size_t>(b) * cin_ + c) * taps + t) * block + lane] = weight_[(static_cast<size_t>(o) * cin_ + c) * taps + t];
      }
    }
  }
}

void Conv::fold_batch_norm(std::span<const float> gamma, std::span<const float> beta, std::span<const float> mean,
                           std::span<const float> var, float eps) {
  const size_t n = static_cast<size_t>(cout_);
  if (gamma.size() != n || beta.size() != n || mean.size() != n || var.size() != n) {
    fail("batch norm after a convolution with {} outputs has the wrong size", cout_);
  }
  const size_t per_out = static_cast<size_t>(cin_) * k_ * k_;
  for (size_t o = 0; o < n; ++o) {
    const float scale = gamma[o] / std::sqrt(var[o] + eps);
    for (size_t i = 0; i < per_out; ++i) weight_[o * per_out + i] *= scale;
    bias_[o] = (bias_[o] - mean[o]) * scale + beta[o];
  }
  pack();
}

Conv Conv::merged_inputs(int group) const {
  if (group <= 0 || cin_ % group != 0) fail("cannot merge {} inputs in groups of {}", cin_, group);
  const int taps = k_ * k_;
  const int merged = cin_ / group;
  std::vector<float> w(static_cast<size_t>(cout_) * merged * taps, 0.0f);
  for (int o = 0; o < cout_; ++o) {
    for (int c = 0; c < cin_; ++c) {
      for (int t = 0; t < taps; ++t) {
        w[(static_cast<size_t>(o) * merged + c / group) * taps + t] += weight_[(static_cast<size_t>(o) * cin_ + c) * taps + t];
      }
    }
  }
  return Conv(merged, cout_, k_, w, bias_);
}

void Conv::run(std::span<const float* const> in, FeatureMap& out, Activation act, const FeatureMap* residual) const {
  if (static_cast<int>(in.size()) != cin_ || out.channels() != cout_) {
    fail("convolution {}->{}: given {} input planes and an output of {} channels", cin_, cout_, in.size(), out.channels());
  }
  const KernelSet& k = kernels();
  if (packed_block_ > k.max_block || packed_block_ != choose_block()) {
    fail("convolution packed for blocks of {} outputs, which the {} kernels do not use: built before force_kernel_isa()",
         packed_block_, k.isa);
  }
  std::vector<float*> out_planes(cout_);
  for (int o = 0; o < cout_; ++o) out_planes[o] = out.row(o, 0);
  std::vector<const float*> res_planes;
  if (residual) {
    if (residual->channels() != cout_ || residual->height() != out.height() || residual->width() != out.width()) {
      fail("convolution residual of the wrong shape");
    }
    res_planes = residual->planes();
  }
  ConvJob job;
  job.in = in.data();
  job.cin = cin_;
  job.cout = cout_;
  job.width = out.width();
  job.stride = out.stride();
  job.packed = packed_.data();
  job.bias = packed_bias_.data();
  job.out = out_planes.data();
  job.residual = residual ? res_planes.data() : nullptr;
  job.act = act;
  const int slot = static_cast<int>(std::find(std::begin(kBlocks), std::end(kBlocks), packed_block_) - std::begin(kBlocks));
  const ConvFn fn = k_ == 3 ? k.conv3x3[slot] : k.conv1x1[slot];
  parallel_rows(out.height(), [&](int y0, int y1) { fn(job, y0, y1); });
}

DepthwiseConv::DepthwiseConv(int channels, std::span<const float> weight, std::span<const float> bias)
    : channels_(channels), weight_(weight.begin(), weight.end()), bias_(bias.begin(), bias.end()) {
  if (weight_.size() != static_cast<size_t>(channels) * 9 || bias_.size() != static_cast<size_t>(channels)) {
    fail("depthwise convolution of {} channels: {} weights and {} biases do not fit", channels, weight_.size(), bias_.size());
  }
}

void DepthwiseConv::run(std::span<const float* const> in, FeatureMap& out, Activation act) const {
  if (static_cast<int>(in.size()) != channels_ || out.channels() != channels_) {
    fail("depthwise convolution of {} channels: given {} planes and an output of {}", channels_, in.size(), out.channels());
  }
  std::vector<float*> out_planes(channels_);
  for (int c = 0; c < channels_; ++c) out_planes[c] = out.row(c, 0);
  DepthwiseJob job;
  job.in = in.data();
  job.channels = channels_;
  job.width = out.width();
  job.stride = out.stride();
  job.weight = weight_.data();
  job.bias = bias_.data();
  job.out = out_planes.data();
  job.act = act;
  const KernelSet& k = kernels();
  parallel_rows(out.height(), [&](int y0, int y1) { k.depthwise3x3(job, y0, y1); });
}

}  // namespace darkslam::enhance::nn
