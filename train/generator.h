// The generator: Zero-DCE++'s topology (Li, Guo and Loy, TPAMI 2021) trained with our own
// objective. Seven depthwise-separable convolutions (32 channels) run on the input downscaled by
// `scale` and predict one curve map r in (-1, 1) per colour; the full-size output is eight
// light-enhancement curves LE(x) = x + r (x^2 - x). The state-dict names and layouts are
// Zero-DCE++'s, so the exported weights run through the project's own kernels
// (src/enhance/zerodcepp.cpp) with no new inference code: the same cost per frame as Zero-DCE++.
#pragma once

#include <torch/torch.h>

#include <filesystem>
#include <string>

namespace darkslam::train {

// Depthwise 3x3 then pointwise 1x1, no activation between (Zero-DCE++'s CSDN_Tem).
struct SeparableImpl : torch::nn::Module {
  SeparableImpl(int cin, int cout);
  torch::Tensor forward(const torch::Tensor& x);
  torch::nn::Conv2d depth_conv{nullptr}, point_conv{nullptr};
};
TORCH_MODULE(Separable);

struct GeneratorOutput {
  torch::Tensor image;  // N x 3 x H x W, the enhanced input (unclamped, as the reference)
  torch::Tensor curve;  // N x 3 x H/scale x W/scale, the curve map before upsampling
};

struct CurveGeneratorImpl : torch::nn::Module {
  static constexpr int kChannels = 32;
  static constexpr int kIterations = 8;
  CurveGeneratorImpl();
  // x: N x 3 x H x W in [0, 1]. The network runs at floor(H / scale) x floor(W / scale), as
  // the inference code does.
  GeneratorOutput forward(const torch::Tensor& x, int scale);
  Separable e_conv1{nullptr}, e_conv2{nullptr}, e_conv3{nullptr}, e_conv4{nullptr}, e_conv5{nullptr},
      e_conv6{nullptr}, e_conv7{nullptr};
};
TORCH_MODULE(CurveGenerator);

// The model name written into exported manifests and checked by `learned:` (src/enhance).
inline constexpr const char* kModelName = "darkslam-curve-gan";

// Writes the weights in the project's format (../shared/README.md: a JSON manifest beside a
// flat little-endian float32 .bin, state-dict order) to `manifest` (NAME.json) and NAME.f32.bin,
// each through a temporary file and a rename. `provenance` goes into the manifest verbatim.
void export_weights(CurveGenerator& g, const std::filesystem::path& manifest, const std::string& provenance_json);
// Loads weights written by export_weights (or Zero-DCE++'s own file: same names and shapes).
// Error naming the file and the tensor for a missing tensor or another shape.
void import_weights(CurveGenerator& g, const std::filesystem::path& manifest);

}  // namespace darkslam::train
