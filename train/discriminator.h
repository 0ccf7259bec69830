// EnlightenGAN's two critics, smaller (this trains on a 2-core CPU): a global one on the whole
// crop at half resolution and a local one on random 32x32 patches. Stride-2 4x4 convolutions with leaky ReLU, ending in a 1-channel score
// map (a PatchGAN); no normalization layers, as EnlightenGAN's discriminators.
#pragma once

#include <torch/torch.h>

namespace darkslam::train {

struct CriticImpl : torch::nn::Module {
  // `downsamplings` stride-2 layers from `width` channels, doubling up to 8 x width; `pool`:
  // the input is average-pooled by this factor first.
  CriticImpl(int downsamplings, int width, int pool = 1);
  torch::Tensor forward(const torch::Tensor& x);
  int pool = 1;
  torch::nn::Sequential net{nullptr};
};
TORCH_MODULE(Critic);

}  // namespace darkslam::train
