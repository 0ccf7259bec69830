// Training images and the batches drawn from them. A source is an image folder or any dataset
// `darkslam run` reads (TUM, EuRoC, KITTI layouts, a video): one's own dark footage, without
// ground truth, is a training source as it is.
#pragma once

#include <torch/torch.h>

#include <opencv2/core/mat.hpp>

#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

namespace darkslam::train {

struct ImageSet {
  std::vector<cv::Mat> images;  // 8-bit BGR, longer side at most the load's max_side
  std::vector<std::string> sources;  // one line per source: "PATH: N images"
};

// Loads every source (at most `max_per_source` frames of each, evenly spaced). `option` names
// the command-line option in errors: a missing or unreadable source, one without images, an
// unreadable image.
ImageSet load_image_set(const std::vector<std::filesystem::path>& sources, const std::string& option, int max_side,
                        int max_per_source);

// N random size x size crops (flipped left-right at random), RGB in [0, 1]: N x 3 x size x size.
// Images smaller than the crop are scaled up first.
torch::Tensor random_crops(const ImageSet& set, int n, int size, std::mt19937_64& rng);

// Two low-light renderings of the same crops through the project's sensor model
// (src/sim/sensor_model.h: shot, read and quantization noise, full well 10 000 e-, read noise
// 3 e-): the crop's sRGB gray decoded to linear light, times an exposure factor drawn
// log-uniformly from [min_exposure, max_exposure] per crop, exposed twice with independent
// noise. Gray in all three channels, in [0, 1].
struct NoisyPair {
  torch::Tensor a, b;  // N x 3 x size x size
};
NoisyPair noisy_pairs(const ImageSet& set, int n, int size, double min_exposure, double max_exposure,
                      std::mt19937_64& rng);

// The sequence of random draws for step `step`: independent of earlier steps, so a resumed run
// draws what the uninterrupted one would have.
std::mt19937_64 step_rng(uint64_t seed, int64_t step);

}  // namespace darkslam::train
