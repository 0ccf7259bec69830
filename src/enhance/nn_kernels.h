// Internal to nn.cpp: the inner loops, compiled once per instruction set (nn_kernels.inl).
#pragma once

#include <cstddef>

#include "enhance/nn.h"

namespace darkslam::enhance::nn {

// One convolution over output rows [y0, y1). Planes follow FeatureMap's layout: pointers to
// pixel (0, 0), all with the same row stride, readable one pixel (and one vector) past every edge.
struct ConvJob {
  const float* const* in = nullptr;  // cin planes
  int cin = 0;
  int cout = 0;
  int width = 0;
  std::ptrdiff_t stride = 0;
  const float* packed = nullptr;  // [cout / block][cin][k * k][block], block as chosen by the layer
  const float* bias = nullptr;    // padded to whole blocks
  float* const* out = nullptr;    // cout planes
  const float* const* residual = nullptr;  // cout planes or null
  Activation act = Activation::None;
};

struct DepthwiseJob {
  const float* const* in = nullptr;  // channels planes
  int channels = 0;
  int width = 0;
  std::ptrdiff_t stride = 0;
  const float* weight = nullptr;  // [channels][9]
  const float* bias = nullptr;
  float* const* out = nullptr;
  Activation act = Activation::None;
};

// Per-pixel loops of the learned models' outputs, over n contiguous floats.
struct PixelKernels {
  // out = LE^steps(x) with LE(v) = v + r (v^2 - v) and r = r0 (1 - f) + r1 f (Zero-DCE++).
  void (*curve_shared)(const float* x, const float* r0, const float* r1, float f, int steps, int n, float* out);
  // out = LE_{steps-1}(...LE_0(x)) with LE_k(v) = v + r[k] (v^2 - v) (Zero-DCE).
  void (*curve_steps)(const float* x, const float* const* r, int steps, int n, float* out);
  // out = clamp(x / clamp(s + x, 1e-4, 1), 0, 1) (SCI).
  void (*retinex)(const float* x, const float* s, int n, float* out);
  // out = floor(clip(v * 255 + offset, 0, 255)).
  void (*to_u8)(const float* v, float offset, int n, unsigned char* out);
};

using ConvFn = void (*)(const ConvJob& job, int y0, int y1);

// Output channels computed together (one accumulator register each): a layer with few outputs
// takes the smallest block that holds them, others the largest.
inline constexpr int kBlocks[] = {4, 8, 16};

struct KernelSet {
  const char* isa;
  int max_block;         // the largest of kBlocks this set has
  ConvFn conv3x3[3];     // per kBlocks entry (null above max_block)
  ConvFn conv1x1[3];
  void (*depthwise3x3)(const DepthwiseJob& job, int y0, int y1);
  PixelKernels pixels;
};

namespace baseline {
extern const KernelSet kernel_set;
}
namespace avx2 {
extern const KernelSet kernel_set;
}
namespace avx512 {
extern const KernelSet kernel_set;
}

// The best set this CPU supports, chosen once.
const KernelSet& kernels();

}  // namespace darkslam::enhance::nn
