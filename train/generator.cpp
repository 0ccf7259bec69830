#include "generator.h"

#include <nlohmann/json.hpp>

#include <fstream>

#include "common/error.h"
#include "enhance/weights.h"
#include "io/atomic_file.h"
#include "io/binary.h"

namespace darkslam::train {

namespace F = torch::nn::functional;

SeparableImpl::SeparableImpl(int cin, int cout) {
  depth_conv = register_module("depth_conv", torch::nn::Conv2d(torch::nn::Conv2dOptions(cin, cin, 3).padding(1).groups(cin)));
  point_conv = register_module("point_conv", torch::nn::Conv2d(torch::nn::Conv2dOptions(cin, cout, 1)));
}

torch::Tensor SeparableImpl::forward(const torch::Tensor& x) { return point_conv(depth_conv(x)); }

CurveGeneratorImpl::CurveGeneratorImpl() {
  const int c = kChannels;
  e_conv1 = register_module("e_conv1", Separable(3, c));
  e_conv2 = register_module("e_conv2", Separable(c, c));
  e_conv3 = register_module("e_conv3", Separable(c, c));
  e_conv4 = register_module("e_conv4", Separable(c, c));
  e_conv5 = register_module("e_conv5", Separable(2 * c, c));
  e_conv6 = register_module("e_conv6", Separable(2 * c, c));
  e_conv7 = register_module("e_conv7", Separable(2 * c, 3));
  // Zero-DCE's initialization: N(0, 0.02) weights, so the curves start near the identity.
  torch::NoGradGuard no_grad;
  for (auto& p : named_parameters()) {
    if (p.key().ends_with(".weight")) p.value().normal_(0.0, 0.02);
    else p.value().zero_();
  }
}

GeneratorOutput CurveGeneratorImpl::forward(const torch::Tensor& x, int scale) {
  const int64_t h = x.size(2), w = x.size(3);
  torch::Tensor x_down = x;
  if (scale != 1) {
    const std::vector<int64_t> size{std::max<int64_t>(1, h / scale), std::max<int64_t>(1, w / scale)};
    x_down = F::interpolate(x, F::InterpolateFuncOptions().size(size).mode(torch::kBilinear).align_corners(false));
  }
  auto x1 = torch::relu(e_conv1(x_down));
  auto x2 = torch::relu(e_conv2(x1));
  auto x3 = torch::relu(e_conv3(x2));
  auto x4 = torch::relu(e_conv4(x3));
  auto x5 = torch::relu(e_conv5(torch::cat({x3, x4}, 1)));
  auto x6 = torch::relu(e_conv6(torch::cat({x2, x5}, 1)));
  auto r = torch::tanh(e_conv7(torch::cat({x1, x6}, 1)));
  torch::Tensor r_full = r;
  if (scale != 1) {
    r_full = F::interpolate(r, F::InterpolateFuncOptions().size(std::vector<int64_t>{h, w}).mode(torch::kBilinear).align_corners(true));
  }
  torch::Tensor y = x;
  for (int i = 0; i < kIterations; ++i) y = y + r_full * (y * y - y);
  return {y, r};
}

void export_weights(CurveGenerator& g, const std::filesystem::path& manifest, const std::string& provenance_json) {
  if (manifest.extension() != ".json") fail("--out {}: expected a file name ending in .json", manifest.string());
  std::filesystem::path bin = manifest;
  bin.replace_extension(".f32.bin");
  std::string data;
  nlohmann::json tensors = nlohmann::json::array();
  size_t offset = 0;
  for (const auto& p : g->named_parameters()) {
    const torch::Tensor t = p.value().detach().contiguous().to(torch::kFloat32);
    const auto n = static_cast<size_t>(t.numel());
    data.append(reinterpret_cast<const char*>(t.data_ptr<float>()), n * sizeof(float));
    tensors.push_back({{"name", p.key()}, {"shape", t.sizes().vec()}, {"numel", n}, {"offset_floats", offset}});
    offset += n;
  }
  nlohmann::json j;
  j["model"] = kModelName;
  j["topology"] = "zerodcepp";
  j["provenance"] = nlohmann::json::parse(provenance_json);
  j["bin"] = bin.filename().string();
  j["dtype"] = "float32";
  j["endianness"] = "little";
  j["layout"] = "C-order (row-major); Conv2d weight = [out_ch, in_ch/groups, kh, kw]";
  j["total_floats"] = offset;
  j["total_bytes"] = offset * sizeof(float);
  j["bin_crc32"] = io::crc32_of(reinterpret_cast<const uint8_t*>(data.data()), data.size());
  j["tensors"] = tensors;
  // Each file is written under a temporary name and renamed; the manifest last, and it names
  // the data's CRC-32, so that a stop between the two renames leaves a pair the loader refuses
  // rather than new weights under an old manifest.
  io::write_text_atomic(bin, data);
  io::write_text_atomic(manifest, j.dump(1) + "\n");
}

void import_weights(CurveGenerator& g, const std::filesystem::path& manifest) {
  const auto w = enhance::WeightFile::load(manifest);
  torch::NoGradGuard no_grad;
  for (auto& p : g->named_parameters()) {
    const auto span = w.tensor(p.key(), p.value().sizes().vec());
    p.value().copy_(torch::from_blob(const_cast<float*>(span.data()), p.value().sizes(), torch::kFloat32));
  }
}

}  // namespace darkslam::train
