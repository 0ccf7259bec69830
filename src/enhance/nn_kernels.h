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
  const float* packed = nullptr;  // [cout / block][cin][k * k][block] (block = KernelSet::block)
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

struct KernelSet {
  const char* isa;
  int block;  // output channels computed together
  void (*conv3x3)(const ConvJob& job, int y0, int y1);
  void (*conv1x1)(const ConvJob& job, int y0, int y1);
  void (*depthwise3x3)(const DepthwiseJob& job, int y0, int y1);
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
