// The training objective's terms. Images are N x 3 x H x W in [0, 1] (RGB); "gray" is their
// channel mean. Every term returns a scalar tensor.
//
//  - EnlightenGAN (Jiang et al., TIP 2021): a relativistic LSGAN between a global
//    discriminator and the generator, an LSGAN on random local patches, and a
//    self-feature-preserving loss between input and output.
//  - Zero-DCE (Guo et al., CVPR 2020): exposure control, spatial consistency, colour constancy
//    and illumination smoothness of the curve map.
//  - The task loss: two noisy renderings of one frame, enhanced, should give the same corners
//    and matchable patches (repeatability and local normalized cross-correlation).
#pragma once

#include <torch/torch.h>

namespace darkslam::train {

torch::Tensor gray(const torch::Tensor& rgb);

// Relativistic average LSGAN (EnlightenGAN's global loss). c_real, c_fake: critic scores
// (N x 1 x h x w maps, averaged per image). The discriminator's and the generator's losses.
torch::Tensor relativistic_d_loss(const torch::Tensor& c_real, const torch::Tensor& c_fake);
torch::Tensor relativistic_g_loss(const torch::Tensor& c_real, const torch::Tensor& c_fake);
// Plain LSGAN (EnlightenGAN's local loss): D pushes real to 1 and fake to 0, G fake to 1.
torch::Tensor lsgan_d_loss(const torch::Tensor& c_real, const torch::Tensor& c_fake);
torch::Tensor lsgan_g_loss(const torch::Tensor& c_fake);

// Self-feature preservation. EnlightenGAN compares VGG-16 features of input and output; VGG's
// ImageNet weights cannot be had here (nothing downloaded), so the features are fixed ones
// that, like VGG's early layers after instance normalization, describe structure and not
// brightness: the horizontal and vertical Sobel gradients of the gray image at three scales
// (1, 1/2, 1/4), each map normalized to zero mean and unit variance per image.
torch::Tensor self_feature_loss(const torch::Tensor& input, const torch::Tensor& output);

// Zero-DCE's exposure control: mean of (16x16 patch mean - target)^2 on the gray output.
torch::Tensor exposure_loss(const torch::Tensor& output, double target, int patch = 16);
// Zero-DCE's spatial consistency: the differences between 4x4-pooled gray neighbours (left,
// right, up, down) keep their input values.
torch::Tensor spatial_consistency_loss(const torch::Tensor& input, const torch::Tensor& output);
// Zero-DCE's colour constancy: the channel means of the output agree.
torch::Tensor color_constancy_loss(const torch::Tensor& output);
// Zero-DCE's illumination smoothness: total variation of the curve map.
torch::Tensor smoothness_loss(const torch::Tensor& curve);

// The task loss on two enhanced renderings a, b of the same frame (N x 3 x H x W each):
//   repeatability: L1 between their corner maps (Shi-Tomasi-like response det / trace of the
//     Gaussian-weighted structure tensor, each divided by its image mean, so a gain does not
//     count but noise amplified into corners does);
//   matchability: 1 - the local zero-mean normalized cross-correlation of 9x9 patches,
//     weighted by the patch's structure so that textured patches count.
torch::Tensor task_loss(const torch::Tensor& a, const torch::Tensor& b);

}  // namespace darkslam::train
