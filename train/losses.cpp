#include "losses.h"

namespace darkslam::train {

namespace F = torch::nn::functional;

namespace {

torch::Tensor per_image_mean(const torch::Tensor& c) { return c.mean({1, 2, 3}); }

torch::Tensor avg_pool(const torch::Tensor& x, int k) {
  return F::avg_pool2d(x, F::AvgPool2dFuncOptions(k).stride(1).padding(k / 2).count_include_pad(false));
}

// Sobel gradients of a N x 1 x H x W map (replicate border).
std::pair<torch::Tensor, torch::Tensor> sobel(const torch::Tensor& g) {
  static const torch::Tensor kx =
      torch::tensor({-1.0f, 0.0f, 1.0f, -2.0f, 0.0f, 2.0f, -1.0f, 0.0f, 1.0f}).view({1, 1, 3, 3}) / 8.0f;
  const auto padded = F::pad(g, F::PadFuncOptions({1, 1, 1, 1}).mode(torch::kReplicate));
  const auto gx = F::conv2d(padded, kx);
  const auto gy = F::conv2d(padded, kx.transpose(2, 3));
  return {gx, gy};
}

torch::Tensor standardize(const torch::Tensor& m) {
  const auto mean = m.mean({1, 2, 3}, true);
  const auto sd = (m - mean).pow(2).mean({1, 2, 3}, true).add(1e-8).sqrt();
  return (m - mean) / sd;
}

torch::Tensor gaussian_blur(const torch::Tensor& x, double sigma) {
  const int r = static_cast<int>(std::ceil(2.5 * sigma));
  auto t = torch::arange(-r, r + 1, torch::kFloat32);
  auto k = torch::exp(-t * t / (2.0 * sigma * sigma));
  k = k / k.sum();
  const auto kh = k.view({1, 1, 1, 2 * r + 1});
  const auto kv = k.view({1, 1, 2 * r + 1, 1});
  auto p = F::pad(x, F::PadFuncOptions({r, r, r, r}).mode(torch::kReplicate));
  return F::conv2d(F::conv2d(p, kh), kv);
}

// det / trace of the structure tensor: large at corners, small on edges and flat areas.
torch::Tensor corner_map(const torch::Tensor& g) {
  const auto [gx, gy] = sobel(g);
  const auto sxx = gaussian_blur(gx * gx, 1.5), syy = gaussian_blur(gy * gy, 1.5), sxy = gaussian_blur(gx * gy, 1.5);
  return (sxx * syy - sxy * sxy) / (sxx + syy + 1e-6);
}

}  // namespace

torch::Tensor gray(const torch::Tensor& rgb) { return rgb.mean(1, true); }

torch::Tensor relativistic_d_loss(const torch::Tensor& c_real, const torch::Tensor& c_fake) {
  const auto r = per_image_mean(c_real), f = per_image_mean(c_fake);
  return 0.5 * ((r - f.mean() - 1.0).pow(2).mean() + (f - r.mean()).pow(2).mean());
}

torch::Tensor relativistic_g_loss(const torch::Tensor& c_real, const torch::Tensor& c_fake) {
  const auto r = per_image_mean(c_real), f = per_image_mean(c_fake);
  return 0.5 * ((r - f.mean()).pow(2).mean() + (f - r.mean() - 1.0).pow(2).mean());
}

torch::Tensor lsgan_d_loss(const torch::Tensor& c_real, const torch::Tensor& c_fake) {
  return 0.5 * ((c_real - 1.0).pow(2).mean() + c_fake.pow(2).mean());
}

torch::Tensor lsgan_g_loss(const torch::Tensor& c_fake) { return 0.5 * (c_fake - 1.0).pow(2).mean(); }

torch::Tensor self_feature_loss(const torch::Tensor& input, const torch::Tensor& output) {
  auto gi = gray(input), go = gray(output);
  torch::Tensor total = torch::zeros({});
  for (int s = 0; s < 3; ++s) {
    if (s > 0) {
      gi = F::avg_pool2d(gi, F::AvgPool2dFuncOptions(2));
      go = F::avg_pool2d(go, F::AvgPool2dFuncOptions(2));
    }
    const auto [ix, iy] = sobel(gi);
    const auto [ox, oy] = sobel(go);
    total = total + (standardize(ix) - standardize(ox)).pow(2).mean() + (standardize(iy) - standardize(oy)).pow(2).mean();
  }
  return total / 6.0;
}

torch::Tensor exposure_loss(const torch::Tensor& output, double target, int patch) {
  const auto m = F::avg_pool2d(gray(output), F::AvgPool2dFuncOptions(patch));
  return (m - target).pow(2).mean();
}

torch::Tensor spatial_consistency_loss(const torch::Tensor& input, const torch::Tensor& output) {
  const auto pi = F::avg_pool2d(gray(input), F::AvgPool2dFuncOptions(4));
  const auto po = F::avg_pool2d(gray(output), F::AvgPool2dFuncOptions(4));
  const auto diffs = [](const torch::Tensor& p) {
    using torch::indexing::Slice;
    return std::array<torch::Tensor, 2>{p.index({Slice(), Slice(), Slice(), Slice(1, torch::indexing::None)}) -
                                            p.index({Slice(), Slice(), Slice(), Slice(torch::indexing::None, -1)}),
                                        p.index({Slice(), Slice(), Slice(1, torch::indexing::None), Slice()}) -
                                            p.index({Slice(), Slice(), Slice(torch::indexing::None, -1), Slice()})};
  };
  const auto di = diffs(pi), d_o = diffs(po);
  // Each neighbour difference appears twice in Zero-DCE's four directions (left/right, up/down).
  return 2.0 * ((d_o[0] - di[0]).pow(2).mean() + (d_o[1] - di[1]).pow(2).mean());
}

torch::Tensor color_constancy_loss(const torch::Tensor& output) {
  const auto m = output.mean({2, 3});  // N x 3
  const auto r = m.select(1, 0), g = m.select(1, 1), b = m.select(1, 2);
  const auto drg = (r - g).pow(2), drb = (r - b).pow(2), dgb = (g - b).pow(2);
  return (drg.pow(2) + drb.pow(2) + dgb.pow(2) + 1e-12).sqrt().mean();
}

torch::Tensor smoothness_loss(const torch::Tensor& curve) {
  using torch::indexing::None;
  using torch::indexing::Slice;
  const auto dh = curve.index({Slice(), Slice(), Slice(1, None), Slice()}) - curve.index({Slice(), Slice(), Slice(None, -1), Slice()});
  const auto dw = curve.index({Slice(), Slice(), Slice(), Slice(1, None)}) - curve.index({Slice(), Slice(), Slice(), Slice(None, -1)});
  return dh.pow(2).mean() + dw.pow(2).mean();
}

torch::Tensor task_loss(const torch::Tensor& a, const torch::Tensor& b) {
  const auto ga = gray(a), gb = gray(b);
  const auto ca = corner_map(ga), cb = corner_map(gb);
  const auto na = ca / (ca.mean({1, 2, 3}, true) + 1e-8), nb = cb / (cb.mean({1, 2, 3}, true) + 1e-8);
  const auto repeatability = (na - nb).abs().mean();

  const int k = 9;
  const auto ma = avg_pool(ga, k), mb = avg_pool(gb, k);
  const auto va = (avg_pool(ga * ga, k) - ma * ma).clamp_min(0.0), vb = (avg_pool(gb * gb, k) - mb * mb).clamp_min(0.0);
  const auto cov = avg_pool(ga * gb, k) - ma * mb;
  const auto ncc = cov / ((va * vb + 1e-12).sqrt() + 1e-6);
  const auto weight = (0.5 * (na + nb)).detach();
  const auto matchability = ((1.0 - ncc) * weight).sum() / (weight.sum() + 1e-8);
  return repeatability + matchability;
}

}  // namespace darkslam::train
