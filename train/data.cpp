#include "data.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "io/dataset.h"
#include "sim/sensor_model.h"
#include "sim/simulator.h"

namespace darkslam::train {

ImageSet load_image_set(const std::vector<std::filesystem::path>& sources, const std::string& option, int max_side,
                        int max_per_source) {
  if (sources.empty()) fail("{}: give at least one image folder or dataset", option);
  ImageSet set;
  for (const auto& source : sources) {
    std::error_code ec;
    if (!std::filesystem::exists(source, ec)) fail("{} {}: no such file or folder", option, source.string());
    io::DatasetOptions o;
    o.fps = 1.0;
    o.color = io::ColorMode::Color;
    o.mixed_sizes = true;
    std::unique_ptr<io::Dataset> d;
    try {
      d = io::open_dataset(source.string(), o);
    } catch (const Error& e) {
      fail("{} {}: not an image folder or dataset: {}", option, source.string(), e.what());
    }
    const size_t total = d->size();
    const size_t step = total > static_cast<size_t>(max_per_source) ? (total + max_per_source - 1) / max_per_source : 1;
    size_t kept = 0;
    for (size_t i = 0;; ++i) {
      std::optional<io::Frame> f;
      try {
        f = d->next();
      } catch (const Error& e) {
        fail("{} {}: {}", option, source.string(), e.what());
      }
      if (!f) break;
      if (i % step != 0 || kept >= static_cast<size_t>(max_per_source)) continue;
      cv::Mat img = f->image;
      const int side = std::max(img.cols, img.rows);
      if (side > max_side) {
        const double s = static_cast<double>(max_side) / side;
        cv::resize(img, img, cv::Size(), s, s, cv::INTER_AREA);
      }
      set.images.push_back(img);
      ++kept;
    }
    if (kept == 0) fail("{} {}: no images in it", option, source.string());
    set.sources.push_back(source.string() + ": " + std::to_string(kept) + " images");
  }
  return set;
}

std::mt19937_64 step_rng(uint64_t seed, int64_t step) {
  std::seed_seq seq{static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32), static_cast<uint32_t>(step),
                    static_cast<uint32_t>(static_cast<uint64_t>(step) >> 32)};
  return std::mt19937_64(seq);
}

namespace {

// A random crop of a random image, 8-bit BGR, size x size.
cv::Mat random_crop(const ImageSet& set, int size, std::mt19937_64& rng) {
  const cv::Mat& img = set.images[std::uniform_int_distribution<size_t>(0, set.images.size() - 1)(rng)];
  cv::Mat src = img;
  if (img.cols < size || img.rows < size) {
    const double s = static_cast<double>(size) / std::min(img.cols, img.rows);
    cv::resize(img, src, cv::Size(std::max(size, static_cast<int>(std::ceil(img.cols * s))),
                                  std::max(size, static_cast<int>(std::ceil(img.rows * s)))), 0, 0, cv::INTER_LINEAR);
  }
  const int x = std::uniform_int_distribution<int>(0, src.cols - size)(rng);
  const int y = std::uniform_int_distribution<int>(0, src.rows - size)(rng);
  cv::Mat crop = src(cv::Rect(x, y, size, size)).clone();
  if (std::uniform_int_distribution<int>(0, 1)(rng) == 1) cv::flip(crop, crop, 1);
  return crop;
}

// 8-bit BGR or gray -> 3 x H x W RGB float in [0, 1].
torch::Tensor to_tensor(const cv::Mat& img) {
  cv::Mat rgb;
  if (img.channels() == 1) cv::cvtColor(img, rgb, cv::COLOR_GRAY2RGB);
  else cv::cvtColor(img, rgb, cv::COLOR_BGR2RGB);
  cv::Mat f;
  rgb.convertTo(f, CV_32FC3, 1.0 / 255.0);
  return torch::from_blob(f.data, {f.rows, f.cols, 3}, torch::kFloat32).permute({2, 0, 1}).clone();
}

}  // namespace

torch::Tensor random_crops(const ImageSet& set, int n, int size, std::mt19937_64& rng) {
  std::vector<torch::Tensor> out;
  for (int i = 0; i < n; ++i) out.push_back(to_tensor(random_crop(set, size, rng)));
  return torch::stack(out);
}

NoisyPair noisy_pairs(const ImageSet& set, int n, int size, double min_exposure, double max_exposure,
                      std::mt19937_64& rng) {
  std::vector<torch::Tensor> a, b;
  std::uniform_real_distribution<double> log_exposure(std::log(min_exposure), std::log(max_exposure));
  const sim::SensorParams params;  // the benchmark's sensor
  for (int i = 0; i < n; ++i) {
    cv::Mat g;
    cv::cvtColor(random_crop(set, size, rng), g, cv::COLOR_BGR2GRAY);
    const double exposure = std::exp(log_exposure(rng));
    const cv::Mat signal_e = sim::linearize(g) * (exposure * params.full_well_e);
    const sim::SensorModel sensor(params, rng(), g.size());
    a.push_back(to_tensor(sensor.expose(signal_e, 0)));
    b.push_back(to_tensor(sensor.expose(signal_e, 1)));
  }
  return {torch::stack(a), torch::stack(b)};
}

}  // namespace darkslam::train
