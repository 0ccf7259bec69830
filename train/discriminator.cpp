#include "discriminator.h"

namespace darkslam::train {

CriticImpl::CriticImpl(int downsamplings, int width, int pool_by) : pool(pool_by) {
  torch::nn::Sequential s;
  int cin = 3, cout = width;
  for (int i = 0; i < downsamplings; ++i) {
    s->push_back(torch::nn::Conv2d(torch::nn::Conv2dOptions(cin, cout, 4).stride(2).padding(1)));
    s->push_back(torch::nn::LeakyReLU(torch::nn::LeakyReLUOptions().negative_slope(0.2)));
    cin = cout;
    cout = std::min(cout * 2, 8 * width);
  }
  s->push_back(torch::nn::Conv2d(torch::nn::Conv2dOptions(cin, 1, 3).padding(1)));
  net = register_module("net", s);
}

torch::Tensor CriticImpl::forward(const torch::Tensor& x) {
  if (pool == 1) return net->forward(x);
  return net->forward(torch::nn::functional::avg_pool2d(x, torch::nn::functional::AvgPool2dFuncOptions(pool)));
}

}  // namespace darkslam::train
