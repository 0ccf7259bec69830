#include "feature_test_data.h"

#include <algorithm>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "support/test_support.h"

namespace fs = std::filesystem;

namespace darkslam::test {

cv::Mat tum_rpy_frame(size_t index) {
  const fs::path dir = shared_dir() / "data" / "tum_fr1_rpy" / "rgb";
  if (shared_dir().empty() || !fs::is_directory(dir)) return {};
  static std::vector<fs::path> files = [&] {
    std::vector<fs::path> out;
    for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path());
    std::sort(out.begin(), out.end());
    return out;
  }();
  if (index >= files.size()) return {};
  return cv::imread(files[index].string(), cv::IMREAD_GRAYSCALE);
}

cv::Mat noise_texture(cv::Size size, double amplitude, uint64_t seed) {
  cv::Mat noise(size, CV_32F);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, -amplitude, amplitude);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 1.5);
  cv::Mat out;
  noise.convertTo(out, CV_8U, 2.0, 128.0);  // the blur shrinks the spread; stretch it back
  return out;
}

}  // namespace darkslam::test
